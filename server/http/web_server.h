// chuted --http-listen: the read-only web view. Pages (the queue, one job,
// one sweep) are static files built into the binary that draw from the
// JSON endpoints (json_api.h) and the job's event stream
// (event_stream.h); Chart.js comes from Debian's libjs-chart.js. Plain
// HTTP on loopback, HTTPS with --tls-cert/--tls-key, the same rule as the
// gRPC port for tokens beyond loopback. See README "Watching in the browser".
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include <grpcpp/channel.h>

#include "server/http/event_stream.h"
#include "server/http/json_api.h"
#include "server/options.h"

namespace httplib {
class Server;
}

namespace chute::server::http {

// Pages streaming at once, and the HTTP threads (each stream holds one).
inline constexpr int kMaxStreams = 64;
// A request's body (the view is read-only: GETs have none) and its
// header block are refused beyond these.
inline constexpr std::size_t kMaxBodyBytes = 4096;

class WebServer {
 public:
  // Listens on options.http_listen (port 0 picks one), calling the service
  // through `channel`. Throws std::runtime_error naming --http-listen when
  // it cannot. The daemon has checked the loopback rule
  // (require_tls_beyond_loopback) and the TLS files before.
  WebServer(const Options& options, std::shared_ptr<grpc::Channel> channel, std::filesystem::path jobs_dir);
  ~WebServer();  // stops
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  // HOST:PORT as listened on, the port resolved.
  const std::string& address() const { return address_; }
  // Ends the streams and stops listening. Idempotent.
  void stop();

 private:
  void add_routes();

  JsonApi api_;
  EventStreams streams_;
  std::string chart_js_;  // Chart.js as read at start; empty: not installed
  std::unique_ptr<httplib::Server> server_;
  std::string address_;
  std::thread thread_;
};

}  // namespace chute::server::http
