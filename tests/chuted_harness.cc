#include "tests/chuted_harness.h"

#include <gtest/gtest.h>

#include "grpc/health/v1/health.grpc.pb.h"
#include "common/sha256.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <grpcpp/support/client_interceptor.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <sstream>
#include <thread>

#include "common/sha256.h"

namespace chute::test_support {

namespace fs = std::filesystem;

namespace {

// Adds the authorization metadata to every call of a channel, so that the
// helpers below (which make their own contexts) carry a token too.
class BearerInterceptor final : public grpc::experimental::Interceptor {
 public:
  explicit BearerInterceptor(std::string value) : value_(std::move(value)) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(grpc::experimental::InterceptionHookPoints::PRE_SEND_INITIAL_METADATA))
      methods->GetSendInitialMetadata()->insert({"authorization", value_});
    methods->Proceed();
  }

 private:
  std::string value_;
};

class BearerFactory final : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit BearerFactory(std::string value) : value_(std::move(value)) {}
  grpc::experimental::Interceptor* CreateClientInterceptor(grpc::experimental::ClientRpcInfo*) override {
    return new BearerInterceptor(value_);
  }

 private:
  std::string value_;
};

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

bool has_flag(const std::vector<std::string>& flags, const std::string& flag) {
  return std::find(flags.begin(), flags.end(), flag) != flags.end();
}

}  // namespace

std::string token_file_text(const std::vector<TestUser>& users) {
  std::string text = "# written by the test harness\n";
  for (const auto& u : users) {
    chute::Sha256 h;
    h.update(u.token);
    text += u.name + " " + u.role + " " + h.hex() + "\n";
  }
  return text;
}

Chuted::Chuted(const fs::path& data_dir, const std::vector<std::string>& flags, const ChutedSecurity& security)
    : data_dir_(data_dir), security_(security) {
  fs::remove(data_dir / "chuted.addr");
  std::vector<std::string> argv = {CHUTED_BIN, "--listen", "127.0.0.1:0", "--data-dir", data_dir.string(),
                                   "--log-level", "warn"};
  if (!security.users.empty()) {
    fs::create_directories(data_dir);
    write_tokens(security.users);
    argv.insert(argv.end(), {"--token-file", token_file().string()});
  } else if (!has_flag(flags, "--token-file") && !has_flag(flags, "--insecure-no-auth")) {
    argv.push_back("--insecure-no-auth");
  }
  if (!security.tls_cert.empty())
    argv.insert(argv.end(), {"--tls-cert", security.tls_cert.string(), "--tls-key", security.tls_key.string()});
  argv.insert(argv.end(), flags.begin(), flags.end());
  process_ = std::make_unique<ChildProcess>(argv);
  if (!eventually([&] { return fs::exists(data_dir / "chuted.addr"); }, 30))
    throw std::runtime_error("chuted did not start: " + process_->wait(1).err);
  std::ifstream in(data_dir / "chuted.addr");
  std::getline(in, address_);
  channel_ = grpc::CreateChannel(address_, credentials());
  stub_ = v1::ChuteService::NewStub(channel_);
}

std::shared_ptr<grpc::ChannelCredentials> Chuted::credentials() const {
  if (security_.tls_ca.empty()) return grpc::InsecureChannelCredentials();
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = read_text(security_.tls_ca);
  return grpc::SslCredentials(ssl);
}

std::unique_ptr<v1::ChuteService::Stub> Chuted::stub_for(const std::string& token) const {
  std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>> interceptors;
  interceptors.push_back(std::make_unique<BearerFactory>("Bearer " + token));
  return v1::ChuteService::NewStub(grpc::experimental::CreateCustomChannelWithInterceptors(
      address_, credentials(), grpc::ChannelArguments(), std::move(interceptors)));
}

void Chuted::write_tokens(const std::vector<TestUser>& users) const { write_token_file_text(token_file_text(users)); }

void Chuted::write_token_file_text(const std::string& text) const {
  // Written aside and renamed, so that a reload never reads half a file.
  const fs::path tmp = token_file().string() + ".tmp";
  std::ofstream(tmp, std::ios::binary | std::ios::trunc) << text;
  fs::rename(tmp, token_file());
}

void Chuted::reload() { process_->send_signal(SIGHUP); }

std::string Chuted::log() const { return process_->stderr_so_far(); }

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

namespace {

std::string fresh_request_id() {
  static std::atomic<int> counter{0};
  return "test-" + std::to_string(getpid()) + "-" + std::to_string(++counter);
}

}  // namespace

grpc::Status cancel_job(v1::ChuteService::Stub& stub, const std::string& id, v1::Job* job) {
  v1::CancelJobRequest req;
  req.set_job_id(id);
  v1::Job resp;
  auto ctx = deadline_context();
  const auto status = stub.CancelJob(ctx.get(), req, &resp);
  if (job) *job = resp;
  return status;
}

grpc::Status submit(v1::ChuteService::Stub& stub, const v1::JobSpec& spec, v1::Job* job,
                    const std::string& request_id) {
  v1::SubmitJobRequest req;
  req.set_request_id(request_id.empty() ? fresh_request_id() : request_id);
  // No owner: chuted makes the caller (the token's user, or the local user
  // without authentication) the owner.
  *req.mutable_spec() = spec;
  v1::SubmitJobResponse resp;
  auto ctx = deadline_context();
  const auto status = stub.SubmitJob(ctx.get(), req, &resp);
  if (job) *job = resp.job();
  return status;
}

grpc::Status submit_as(v1::ChuteService::Stub& stub, const v1::JobSpec& spec, const std::string& owner,
                       v1::Job* job, int priority) {
  v1::SubmitJobRequest req;
  req.set_request_id(fresh_request_id());
  req.set_owner(owner);
  req.set_priority(priority);
  *req.mutable_spec() = spec;
  v1::SubmitJobResponse resp;
  auto ctx = deadline_context();
  const auto status = stub.SubmitJob(ctx.get(), req, &resp);
  if (job) *job = resp.job();
  return status;
}

std::string http_get(const std::string& host_port, const std::string& path) {
  const auto colon = host_port.rfind(':');
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(std::stoi(host_port.substr(colon + 1))));
  if (inet_pton(AF_INET, host_port.substr(0, colon).c_str(), &addr.sin_addr) != 1) return "";
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return "";
  timeval tv{10, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  std::string out;
  if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0) {
    const std::string request = "GET " + path + " HTTP/1.0\r\nHost: " + host_port + "\r\n\r\n";
    if (send(fd, request.data(), request.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(request.size())) {
      char buf[4096];
      ssize_t n;
      while ((n = recv(fd, buf, sizeof buf, 0)) > 0) out.append(buf, static_cast<std::size_t>(n));
    }
  }
  close(fd);
  return out;
}

bool serving(const std::shared_ptr<grpc::Channel>& channel, double seconds, bool wait_for_ready) {
  auto health = grpc::health::v1::Health::NewStub(channel);
  grpc::health::v1::HealthCheckRequest req;
  grpc::health::v1::HealthCheckResponse resp;
  auto ctx = deadline_context(seconds);
  ctx->set_wait_for_ready(wait_for_ready);
  return health->Check(ctx.get(), req, &resp).ok() &&
         resp.status() == grpc::health::v1::HealthCheckResponse::SERVING;
}

v1::Job get_job(v1::ChuteService::Stub& stub, const std::string& id, grpc::Status* status) {
  v1::GetJobRequest req;
  req.set_job_id(id);
  v1::Job job;
  auto ctx = deadline_context();
  const grpc::Status s = stub.GetJob(ctx.get(), req, &job);
  if (status)
    *status = s;
  else if (!s.ok())
    ADD_FAILURE() << "GetJob " << id << ": " << s.error_code() << " " << s.error_message();
  return job;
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

Fetched fetch_results(v1::ChuteService::Stub& stub, const std::string& id, double seconds) {
  v1::FetchResultsRequest req;
  req.set_job_id(id);
  auto ctx = deadline_context(seconds);
  auto reader = stub.FetchResults(ctx.get(), req);
  Fetched f;
  v1::ResultChunk chunk;
  while (reader->Read(&chunk)) {
    ++f.chunks;
    const std::string& name = chunk.file_name();
    if (chunk.offset() == 0) {
      f.sha256[name] = chunk.sha256_hex();
      f.size[name] = chunk.file_size();
    }
    std::string& bytes = f.data[name];
    if (chunk.offset() != static_cast<std::int64_t>(bytes.size()))
      f.problems.push_back(name + ": chunk at offset " + std::to_string(chunk.offset()) + " after " +
                           std::to_string(bytes.size()) + " bytes");
    bytes += chunk.data();
  }
  f.status = reader->Finish();
  for (const auto& [name, bytes] : f.data) {
    if (static_cast<std::int64_t>(bytes.size()) != f.size[name])
      f.problems.push_back(name + ": " + std::to_string(bytes.size()) + " bytes, announced " +
                           std::to_string(f.size[name]));
    chute::Sha256 h;
    h.update(bytes);
    if (h.hex() != f.sha256[name]) f.problems.push_back(name + ": SHA-256 differs from the announced one");
  }
  return f;
}

}  // namespace chute::test_support
