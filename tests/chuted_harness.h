// A real chuted for integration tests: started on a free loopback port
// with its own data directory, and a gRPC client for it. By default it runs
// with --insecure-no-auth over plain TCP; ChutedSecurity gives it a token
// file and TLS instead, and stub_for(token) clients that carry a token.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "chute/v1/chute_service.grpc.pb.h"
#include "tests/subprocess.h"

namespace chute::test_support {

// One line of a token file the harness writes.
struct TestUser {
  std::string name;
  std::string role;  // "user" or "admin"
  std::string token;
};

// The token file as chuted reads it: `NAME ROLE SHA256(TOKEN)` lines.
std::string token_file_text(const std::vector<TestUser>& users);

struct ChutedSecurity {
  // Non-empty: DATA_DIR/tokens holds these users and chuted gets
  // --token-file; empty: --insecure-no-auth (unless the flags name
  // --token-file themselves).
  std::vector<TestUser> users;
  // Non-empty: chuted serves TLS with this certificate and key, and the
  // harness's clients trust `tls_ca` (see tests/test_certs.h).
  std::filesystem::path tls_cert, tls_key, tls_ca;
};

// Tokens for these users, plain TCP.
inline ChutedSecurity with_tokens(std::vector<TestUser> users) {
  ChutedSecurity s;
  s.users = std::move(users);
  return s;
}

class Chuted {
 public:
  // Starts CHUTED_BIN on 127.0.0.1:0 with `data_dir` and the extra flags
  // and waits until it listens (DATA_DIR/chuted.addr). Throws on failure.
  Chuted(const std::filesystem::path& data_dir, const std::vector<std::string>& flags = {},
         const ChutedSecurity& security = {});
  ~Chuted();

  const std::string& address() const { return address_; }
  // A client that sends no token.
  v1::ChuteService::Stub& stub() { return *stub_; }
  std::shared_ptr<grpc::Channel> channel() { return channel_; }
  // A client every call of which carries `authorization: Bearer TOKEN`.
  std::unique_ptr<v1::ChuteService::Stub> stub_for(const std::string& token) const;
  // Rewrites the token file (the daemon sees it after reload()).
  void write_tokens(const std::vector<TestUser>& users) const;
  void write_token_file_text(const std::string& text) const;
  std::filesystem::path token_file() const { return data_dir_ / "tokens"; }
  // SIGHUP: the daemon rereads the token file.
  void reload();
  // What the daemon has logged so far (stderr).
  std::string log() const;
  // SIGTERM and wait for the exit; returns what the process did.
  ProcessResult terminate(double timeout_seconds = 60);
  // SIGKILL: a crash.
  void kill9();

 private:
  std::shared_ptr<grpc::ChannelCredentials> credentials() const;

  std::filesystem::path data_dir_;
  ChutedSecurity security_;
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
// The same as `owner` (the job's stored owner, what fair scheduling and
// the per-user limits key on) with a priority.
grpc::Status submit_as(v1::ChuteService::Stub& stub, const v1::JobSpec& spec, const std::string& owner,
                       v1::Job* job, int priority = 0);
// GET `path` from HOST:PORT over HTTP/1.0; returns the whole response,
// status line and headers included ("" when it cannot connect).
std::string http_get(const std::string& host_port, const std::string& path);
// Whether the daemon behind `channel` answers its health check SERVING.
// wait_for_ready: wait for a reconnecting channel instead of failing at once.
bool serving(const std::shared_ptr<grpc::Channel>& channel, double seconds = 10, bool wait_for_ready = false);
// GetJob. The status goes to `status`; without one, a status other than
// OK fails the calling test.
v1::Job get_job(v1::ChuteService::Stub& stub, const std::string& id, grpc::Status* status = nullptr);
// CancelJob of `id` (the job as it then stands in `job`, when given).
grpc::Status cancel_job(v1::ChuteService::Stub& stub, const std::string& id, v1::Job* job = nullptr);
// Watches from after_seq to the terminal event (or the deadline); returns
// every message, the snapshot first.
std::vector<v1::WatchJobResponse> watch_all(v1::ChuteService::Stub& stub, const std::string& id,
                                            std::int64_t after_seq = 0, double seconds = 120,
                                            grpc::Status* status = nullptr);
// The job's state once terminal; polls GetJob. Fails after `seconds`.
v1::Job wait_terminal(v1::ChuteService::Stub& stub, const std::string& id, double seconds = 120);
// Everything one FetchResults stream sent, file by file.
struct Fetched {
  grpc::Status status;
  int chunks = 0;
  std::map<std::string, std::string> data;     // file name -> its bytes
  std::map<std::string, std::string> sha256;   // as each file's first chunk gives it
  std::map<std::string, std::int64_t> size;    // likewise
  // Chunks at a wrong offset, and files whose bytes do not match the size
  // and SHA-256 their first chunk announced; empty when all is well.
  std::vector<std::string> problems;
};
// Reads a whole FetchResults stream and checks every file against its
// announced size and digest.
Fetched fetch_results(v1::ChuteService::Stub& stub, const std::string& id, double seconds = 60);
// Polls until `pred` holds or `seconds` pass; returns whether it held.
bool eventually(const std::function<bool()>& pred, double seconds = 30);

}  // namespace chute::test_support
