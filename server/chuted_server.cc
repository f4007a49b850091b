#include "server/chuted_server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/security/server_credentials.h>
#include <grpcpp/server_builder.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <fstream>

#include "server/listen_credentials.h"

namespace chute::server {

namespace fs = std::filesystem;

ChutedServer::ChutedServer(const Options& options) : options_(options) {}

std::unique_ptr<ChutedServer> ChutedServer::BuildAndStart(const Options& options) {
  std::unique_ptr<ChutedServer> s(new ChutedServer(options));
  // Before anything is opened: a refused address or bad TLS files leave no trace.
  const auto credentials = listen_credentials(options);
  const fs::path data = options.data_dir;
  const fs::path jobs = data / "jobs";
  fs::create_directories(jobs);
  s->store_ = std::make_unique<JobStore>((data / "jobs.db").string());
  s->hub_ = std::make_unique<EventHub>(jobs);
  s->scheduler_ = std::make_unique<Scheduler>(s->options_, jobs, *s->store_, *s->hub_);
  s->service_ = std::make_unique<ChuteServiceImpl>(s->options_, jobs, *s->store_, *s->hub_, *s->scheduler_);
  s->scheduler_->recover();

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(options.listen, credentials, &port);
  builder.RegisterService(s->service_.get());
  s->server_ = builder.BuildAndStart();
  if (!s->server_ || port == 0) throw std::runtime_error("cannot listen on " + options.listen);
  const auto colon = options.listen.rfind(':');
  s->address_ = options.listen.substr(0, colon) + ":" + std::to_string(port);
  s->server_->GetHealthCheckService()->SetServingStatus(true);
  s->scheduler_->start();
  {
    const fs::path tmp = data / (std::string(kAddressFileName) + ".tmp");
    std::ofstream(tmp) << s->address_ << "\n";
    fs::rename(tmp, data / kAddressFileName);
  }
  spdlog::info("chuted listening on {} ({}, {}; data {}, {} worker(s), {} thread(s) per job)", s->address_,
               options.tls_cert.empty() ? "plain TCP" : "TLS",
               options.insecure_no_auth ? "NO AUTHENTICATION" : "tokens from " + options.token_file, options.data_dir,
               options.workers, options.threads_per_job);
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
  if (hub_) hub_->wake_all();
  if (server_) server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  std::error_code ignored;
  fs::remove(fs::path(options_.data_dir) / kAddressFileName, ignored);
  spdlog::info("stopped");
}

}  // namespace chute::server
