// The whole daemon behind one BuildAndStart: job store, event hub, workers,
// the retention sweeper, the gRPC server with ChuteService, grpc.health.v1
// and reflection (every RPC counted in the metrics), and with
// --metrics-listen the Prometheus endpoint.
#pragma once

#include <memory>
#include <string>

#include <grpcpp/server.h>

#include "server/chute_service.h"
#include "server/data_dir_lock.h"
#include "server/event_hub.h"
#include "server/http/web_server.h"
#include "server/job_store.h"
#include "server/metrics.h"
#include "server/metrics_http.h"
#include "server/options.h"
#include "server/retention.h"
#include "server/scheduler.h"

namespace chute::server {

class ChutedServer {
 public:
  // Opens DATA_DIR (creating it) and locks it (DataDirLock), requeues jobs a crash left RUNNING, starts
  // the workers and listens. Writes the address it listens on to
  // DATA_DIR/chuted.addr. Throws std::runtime_error when it cannot (a bad
  // token file, TLS files or listen address included).
  static std::unique_ptr<ChutedServer> BuildAndStart(const Options& options);
  ~ChutedServer();

  const std::string& address() const { return address_; }
  // Health NOT_SERVING, no new jobs, running jobs checkpointed and requeued,
  // then the server stops. Idempotent.
  void drain();
  // SIGHUP: rereads the token file; a malformed one keeps the old tokens.
  void reload_tokens();

 private:
  explicit ChutedServer(const Options& options);

  Metrics::StoreFigures store_figures();

  Options options_;
  // First member, so released last, after the store is closed.
  std::unique_ptr<DataDirLock> lock_;
  Metrics metrics_;
  std::unique_ptr<JobStore> store_;
  std::unique_ptr<EventHub> hub_;
  std::unique_ptr<Scheduler> scheduler_;
  std::unique_ptr<Retention> retention_;
  std::unique_ptr<MetricsHttpServer> metrics_http_;
  std::unique_ptr<ChuteServiceImpl> service_;
  std::unique_ptr<grpc::Server> server_;
  // With --http-listen; calls service_ through server_'s in-process channel.
  std::unique_ptr<http::WebServer> web_;
  std::string address_;
  bool drained_ = false;
};

inline constexpr const char* kAddressFileName = "chuted.addr";
// With --metrics-listen: the address of GET /metrics, as chuted.addr.
inline constexpr const char* kMetricsAddressFileName = "metrics.addr";
// With --http-listen: the web view's address, as chuted.addr.
inline constexpr const char* kHttpAddressFileName = "http.addr";

}  // namespace chute::server
