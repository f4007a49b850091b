// A real chuted for integration tests: started on a free loopback port
// with its own data directory, and a gRPC client for it.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "chute/v1/chute_service.grpc.pb.h"
#include "tests/subprocess.h"

namespace chute::test_support {

class Chuted {
 public:
  // Starts CHUTED_BIN on 127.0.0.1:0 with `data_dir` and the extra flags
  // and waits until it listens (DATA_DIR/chuted.addr). Throws on failure.
  Chuted(const std::filesystem::path& data_dir, const std::vector<std::string>& flags = {});
  ~Chuted();

  const std::string& address() const { return address_; }
  v1::ChuteService::Stub& stub() { return *stub_; }
  std::shared_ptr<grpc::Channel> channel() { return channel_; }
  // SIGTERM and wait for the exit; returns what the process did.
  ProcessResult terminate(double timeout_seconds = 60);
  // SIGKILL: a crash.
  void kill9();

 private:
  std::unique_ptr<ChildProcess> process_;
  std::string address_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::ChuteService::Stub> stub_;
};

// A loopback TCP port that was free a moment ago (for a daemon that must
// come back on the same address).
int free_port();

// A context with a deadline `seconds` from now.
std::unique_ptr<grpc::ClientContext> deadline_context(double seconds = 10);

// Submits and returns the job (asserting nothing); a fresh request_id each time.
grpc::Status submit(v1::ChuteService::Stub& stub, const v1::JobSpec& spec, v1::Job* job,
                    const std::string& request_id = "");
// Watches from after_seq to the terminal event (or the deadline); returns
// every message, the snapshot first.
std::vector<v1::WatchJobResponse> watch_all(v1::ChuteService::Stub& stub, const std::string& id,
                                            std::int64_t after_seq = 0, double seconds = 120,
                                            grpc::Status* status = nullptr);
// The job's state once terminal; polls GetJob. Fails after `seconds`.
v1::Job wait_terminal(v1::ChuteService::Stub& stub, const std::string& id, double seconds = 120);
// Polls until `pred` holds or `seconds` pass; returns whether it held.
bool eventually(const std::function<bool()>& pred, double seconds = 30);

}  // namespace chute::test_support
