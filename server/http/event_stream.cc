#include "server/http/event_stream.h"

#include <httplib.h>

#include "server/http/http_status.h"

namespace chute::server::http {

namespace {

// A stream is a call with a deadline: a client that vanished while its job
// sent nothing (queued) holds a stream this long at most; a live page
// reconnects with Last-Event-ID and misses nothing.
constexpr std::chrono::minutes kStreamLifetime{5};

bool send(httplib::DataSink& sink, const std::string& text) { return sink.write(text.data(), text.size()); }

}  // namespace

std::unique_ptr<OpenStream> EventStreams::open(const std::string& authorization, const std::string& id,
                                               std::int64_t after_seq, Answer& refusal) {
  std::unique_ptr<OpenStream> s(new OpenStream(*this));
  s->ctx_ = call_context(authorization, kStreamLifetime);
  {
    std::lock_guard lock(mutex_);
    grpc::Status why;
    if (stopped_) why = grpc::Status(grpc::StatusCode::UNAVAILABLE, "chuted is shutting down; watch again later");
    else if (static_cast<int>(open_.size()) >= max_streams_)
      why = grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                         "the web view streams to " + std::to_string(max_streams_) + " pages at once; try again later");
    if (!why.ok()) {
      refusal = {http_status_for(why.error_code()), error_json(why)};
      s->ctx_.reset();
      return nullptr;
    }
    open_.insert(s->ctx_.get());
  }
  v1::WatchJobRequest req;
  req.set_job_id(id);
  req.set_after_seq(after_seq);
  s->reader_ = stub_.WatchJob(s->ctx_.get(), req);
  if (!s->reader_->Read(&s->first_)) {
    const auto status = s->reader_->Finish();
    s->finished_ = true;
    refusal = {http_status_for(status.error_code()), error_json(status)};
    return nullptr;  // ~OpenStream forgets the context
  }
  return s;
}

OpenStream::~OpenStream() {
  if (reader_ && !finished_) {
    ctx_->TryCancel();
    (void)reader_->Finish();
  }
  if (ctx_) owner_.forget(ctx_.get());
}

bool OpenStream::pump(httplib::DataSink& sink) {
  if (!send(sink, "event: snapshot\ndata: " + to_json(first_.snapshot()) + "\n\n")) return false;
  v1::WatchJobResponse msg;
  while (reader_->Read(&msg)) {
    if (!msg.has_event()) continue;
    if (!send(sink, "id: " + std::to_string(msg.event().seq()) + "\nevent: job_event\ndata: " + to_json(msg.event()) +
                        "\n\n"))
      return false;  // the client went away: the destructor cancels the call
  }
  const auto status = reader_->Finish();
  finished_ = true;
  // OK: the job ended. Otherwise the page comes back for the rest
  // (UNAVAILABLE while the daemon restarts, DEADLINE_EXCEEDED after a
  // stream's lifetime).
  (void)send(sink, "event: end\ndata: " + error_json(status) + "\n\n");
  sink.done();
  return true;
}

void EventStreams::stop() {
  std::lock_guard lock(mutex_);
  stopped_ = true;
  for (auto* ctx : open_) ctx->TryCancel();
}

int EventStreams::open_count() const {
  std::lock_guard lock(mutex_);
  return static_cast<int>(open_.size());
}

void EventStreams::forget(grpc::ClientContext* ctx) {
  std::lock_guard lock(mutex_);
  open_.erase(ctx);
}

}  // namespace chute::server::http
