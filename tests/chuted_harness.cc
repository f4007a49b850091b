#include "tests/chuted_harness.h"

#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <fstream>
#include <thread>

namespace chute::test_support {

namespace fs = std::filesystem;

Chuted::Chuted(const fs::path& data_dir, const std::vector<std::string>& flags) {
  fs::remove(data_dir / "chuted.addr");
  std::vector<std::string> argv = {CHUTED_BIN, "--listen", "127.0.0.1:0", "--data-dir", data_dir.string(),
                                   "--log-level", "warn"};
  argv.insert(argv.end(), flags.begin(), flags.end());
  process_ = std::make_unique<ChildProcess>(argv);
  if (!eventually([&] { return fs::exists(data_dir / "chuted.addr"); }, 30))
    throw std::runtime_error("chuted did not start: " + process_->wait(1).err);
  std::ifstream in(data_dir / "chuted.addr");
  std::getline(in, address_);
  channel_ = grpc::CreateChannel(address_, grpc::InsecureChannelCredentials());
  stub_ = v1::ChuteService::NewStub(channel_);
}

Chuted::~Chuted() = default;  // ChildProcess kills a daemon still running

ProcessResult Chuted::terminate(double timeout_seconds) {
  process_->send_signal(SIGTERM);
  return process_->wait(timeout_seconds);
}

void Chuted::kill9() {
  process_->send_signal(SIGKILL);
  process_->wait(10);
}

int free_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof addr;
  if (fd < 0 || bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0)
    throw std::runtime_error("no free port");
  close(fd);
  return ntohs(addr.sin_port);
}

std::unique_ptr<grpc::ClientContext> deadline_context(double seconds) {
  auto ctx = std::make_unique<grpc::ClientContext>();
  ctx->set_deadline(std::chrono::system_clock::now() +
                    std::chrono::milliseconds(static_cast<long long>(seconds * 1000)));
  return ctx;
}

grpc::Status submit(v1::ChuteService::Stub& stub, const v1::JobSpec& spec, v1::Job* job,
                    const std::string& request_id) {
  static std::atomic<int> counter{0};
  v1::SubmitJobRequest req;
  req.set_request_id(request_id.empty() ? "test-" + std::to_string(getpid()) + "-" + std::to_string(++counter)
                                        : request_id);
  req.set_owner("tester");
  *req.mutable_spec() = spec;
  v1::SubmitJobResponse resp;
  auto ctx = deadline_context();
  const auto status = stub.SubmitJob(ctx.get(), req, &resp);
  if (job) *job = resp.job();
  return status;
}

std::vector<v1::WatchJobResponse> watch_all(v1::ChuteService::Stub& stub, const std::string& id,
                                            std::int64_t after_seq, double seconds, grpc::Status* status) {
  auto ctx = deadline_context(seconds);
  v1::WatchJobRequest req;
  req.set_job_id(id);
  req.set_after_seq(after_seq);
  auto reader = stub.WatchJob(ctx.get(), req);
  std::vector<v1::WatchJobResponse> out;
  v1::WatchJobResponse msg;
  while (reader->Read(&msg)) out.push_back(msg);
  const auto s = reader->Finish();
  if (status) *status = s;
  return out;
}

v1::Job wait_terminal(v1::ChuteService::Stub& stub, const std::string& id, double seconds) {
  v1::Job job;
  eventually(
      [&] {
        v1::GetJobRequest req;
        req.set_job_id(id);
        auto ctx = deadline_context();
        if (!stub.GetJob(ctx.get(), req, &job).ok()) return false;
        return job.state() == v1::Job::SUCCEEDED || job.state() == v1::Job::FAILED ||
               job.state() == v1::Job::CANCELLED;
      },
      seconds);
  return job;
}

bool eventually(const std::function<bool()>& pred, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return pred();
}

}  // namespace chute::test_support
