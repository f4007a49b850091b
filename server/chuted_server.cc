#include "jobs/atomic_file.h"
#include "server/chuted_server.h"

#include <grpc/grpc.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/security/server_credentials.h>
#include <grpcpp/server_builder.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <filesystem>
#include <fstream>

#include "server/listen_credentials.h"
#include "server/rpc_metrics.h"
#include "server/slurm_executor.h"

namespace chute::server {

namespace fs = std::filesystem;

ChutedServer::ChutedServer(const Options& options) : options_(options) {}

namespace {

// A request's fields beside its upload and spec (ids, names, framing).
constexpr std::int64_t kRequestMargin = 1024 * 1024;

void write_address_file(const fs::path& data, const char* name, const std::string& address) {
  job::write_file_atomically(data / name, address + "\n");
}

}  // namespace

Metrics::StoreFigures ChutedServer::store_figures() {
  Metrics::StoreFigures f;
  f.jobs_by_state = store_->count_by_state();
  f.queued_by_owner = store_->count_by_owner(v1::Job::QUEUED);
  f.running_by_owner = store_->count_by_owner(v1::Job::RUNNING);
  std::error_code ec;
  const auto space = fs::space(options_.data_dir, ec);
  if (!ec) f.free_disk_bytes = static_cast<double>(space.available);
  return f;
}

std::unique_ptr<ChutedServer> ChutedServer::BuildAndStart(const Options& options) {
  std::unique_ptr<ChutedServer> s(new ChutedServer(options));
  // Before anything is opened: a refused address or bad TLS files leave no trace.
  const auto credentials = listen_credentials(options);
  if (!options.http_listen.empty()) require_tls_beyond_loopback(options, "--http-listen", options.http_listen);
  const fs::path data = options.data_dir;
  const fs::path jobs = data / "jobs";
  fs::create_directories(jobs);
  // Before anything reads or changes the directory's jobs.
  s->lock_ = std::make_unique<DataDirLock>(data);
  s->store_ = std::make_unique<JobStore>((data / "jobs.db").string());
  s->hub_ = std::make_unique<EventHub>(jobs);
  std::unique_ptr<Executor> executor;  // null: local workers
  if (options.executor == "slurm") executor = std::make_unique<SlurmExecutor>(s->options_, *s->hub_, *s->store_);
  s->scheduler_ =
      std::make_unique<Scheduler>(s->options_, jobs, *s->store_, *s->hub_, &s->metrics_, std::move(executor));
  s->service_ = std::make_unique<ChuteServiceImpl>(s->options_, jobs, *s->store_, *s->hub_, *s->scheduler_);
  s->retention_ = std::make_unique<Retention>(s->options_, jobs, *s->store_, *s->hub_);
  s->scheduler_->recover();
  if (!options.metrics_listen.empty()) {
    ChutedServer* self = s.get();
    s->metrics_http_ = std::make_unique<MetricsHttpServer>(
        options.metrics_listen, [self] { return self->metrics_.render(self->store_figures()); });
    write_address_file(data, kMetricsAddressFileName, s->metrics_http_->address());
  }

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  // Without SO_REUSEPORT: a second daemon on the port is refused here
  // instead of silently sharing its connections with the first one.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.AddListeningPort(options.listen, credentials, &port);
  // An upload of --max-upload-mb and the rest of its request fit; a larger
  // one is RESOURCE_EXHAUSTED from gRPC itself, naming both sizes (one
  // within the margin reaches the intake, which names the flag).
  builder.SetMaxReceiveMessageSize(static_cast<int>(
      std::min<std::int64_t>(options.max_upload_mb * 1024 * 1024 + options.max_spec_bytes + kRequestMargin,
                             std::numeric_limits<int>::max())));
  builder.RegisterService(s->service_.get());
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> interceptors;
  interceptors.push_back(std::make_unique<RpcMetricsFactory>(s->metrics_));
  builder.experimental().SetInterceptorCreators(std::move(interceptors));
  s->server_ = builder.BuildAndStart();
  if (!s->server_ || port == 0)
    throw std::runtime_error("cannot listen on " + options.listen + ": port " +
                             options.listen.substr(options.listen.rfind(':') + 1) +
                             " is in use (another chuted?) or the address is not this machine's");
  const auto colon = options.listen.rfind(':');
  s->address_ = options.listen.substr(0, colon) + ":" + std::to_string(port);
  if (!options.http_listen.empty()) {
    // Through the service itself, interceptors included: the web view is
    // one more client, with the browser's token.
    s->web_ = std::make_unique<http::WebServer>(s->options_, s->server_->InProcessChannel(grpc::ChannelArguments{}),
                                                jobs);
    write_address_file(data, kHttpAddressFileName, s->web_->address());
  }
  s->server_->GetHealthCheckService()->SetServingStatus(true);
  s->scheduler_->start();
  s->retention_->start();
  write_address_file(data, kAddressFileName, s->address_);
  spdlog::info("chuted listening on {} ({}, {}; data {}, {} worker(s), {} thread(s) per job{}{}{}{})", s->address_,
               options.tls_cert.empty() ? "plain TCP" : "TLS",
               options.insecure_no_auth ? "NO AUTHENTICATION" : "tokens from " + options.token_file, options.data_dir,
               options.workers, options.threads_per_job, s->metrics_http_ ? ", metrics on " : "",
               s->metrics_http_ ? s->metrics_http_->address() : "", s->web_ ? ", web view on " : "",
               s->web_ ? s->web_->address() : "");
  return s;
}

ChutedServer::~ChutedServer() { drain(); }

void ChutedServer::reload_tokens() {
  if (service_) service_->authenticator().reload();
}

void ChutedServer::drain() {
  if (drained_) return;
  drained_ = true;
  if (!server_) return;  // it never started (BuildAndStart threw): nothing runs, nothing to say
  spdlog::info("draining: no new jobs; running jobs checkpoint and go back to the queue");
  if (server_) server_->GetHealthCheckService()->SetServingStatus(false);
  if (service_) service_->set_draining();
  if (scheduler_) scheduler_->drain();
  if (retention_) retention_->stop();
  if (hub_) hub_->wake_all();
  // Its streams are calls of the service: they end first.
  if (web_) web_->stop();
  if (server_) server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  if (metrics_http_) metrics_http_->stop();
  // Only a daemon that got the lock wrote these (one refused by it must not
  // remove the running daemon's).
  if (lock_) {
    std::error_code ignored;
    fs::remove(fs::path(options_.data_dir) / kAddressFileName, ignored);
    fs::remove(fs::path(options_.data_dir) / kMetricsAddressFileName, ignored);
    fs::remove(fs::path(options_.data_dir) / kHttpAddressFileName, ignored);
  }
  spdlog::info("stopped");
}

}  // namespace chute::server
