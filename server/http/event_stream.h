// A job's WatchJob as server-sent events (text/event-stream), for the job
// page and for scripts: `event: snapshot` (the Job) first, then one
// `event: job_event` per JobEvent with `id: SEQ`, and `event: end` (a
// status) when the service ends the stream. A client that comes back with
// Last-Event-ID (or ?after_seq=) gets the events after it, across a daemon
// restart too: seqs never repeat.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <set>
#include <string>

#include <grpcpp/client_context.h>

#include "chute/v1/chute_service.grpc.pb.h"
#include "server/http/json_api.h"

namespace httplib {
class DataSink;
}

namespace chute::server::http {

class EventStreams;

// One stream that has started: its call's snapshot has come, so the HTTP
// answer is 200 from here on.
class OpenStream {
 public:
  ~OpenStream();
  // Writes the snapshot and every event into `sink` until the service ends
  // the call, the client goes away or the streams stop. Returns false when
  // the client went away.
  bool pump(httplib::DataSink& sink);

 private:
  friend class EventStreams;
  OpenStream(EventStreams& owner) : owner_(owner) {}
  EventStreams& owner_;
  std::unique_ptr<grpc::ClientContext> ctx_;
  std::unique_ptr<grpc::ClientReader<v1::WatchJobResponse>> reader_;
  v1::WatchJobResponse first_;
  bool finished_ = false;
};

class EventStreams {
 public:
  EventStreams(v1::ChuteService::Stub& stub, int max_streams) : stub_(stub), max_streams_(max_streams) {}

  // Starts WatchJob and waits for its snapshot. On failure (a refused token,
  // someone else's job, too many streams: RESOURCE_EXHAUSTED, stopping:
  // UNAVAILABLE) returns null and sets `refusal`.
  std::unique_ptr<OpenStream> open(const std::string& authorization, const std::string& id, std::int64_t after_seq,
                                   Answer& refusal);
  // Cancels every open stream; opens from now on are refused.
  void stop();
  int open_count() const;

 private:
  friend class OpenStream;
  void forget(grpc::ClientContext* ctx);

  v1::ChuteService::Stub& stub_;
  const int max_streams_;
  mutable std::mutex mutex_;
  std::set<grpc::ClientContext*> open_;
  bool stopped_ = false;
};

}  // namespace chute::server::http
