// A tiny HTTP/1.0 responder for Prometheus scrapes on its own thread:
// `GET /metrics` answers the text `body()` returns (text exposition format
// 0.0.4), anything else 404 or 405; one connection at a time, closed after
// each answer. POSIX sockets only.
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <thread>

namespace chute::server {

class MetricsHttpServer {
 public:
  // Listens on HOST:PORT (port 0 picks a free one; an IPv6 host in
  // brackets). Throws std::runtime_error when it cannot.
  MetricsHttpServer(const std::string& listen, std::function<std::string()> body);
  ~MetricsHttpServer();  // stops
  MetricsHttpServer(const MetricsHttpServer&) = delete;
  MetricsHttpServer& operator=(const MetricsHttpServer&) = delete;

  // HOST:PORT as listened on, the port resolved.
  const std::string& address() const { return address_; }
  void stop();

 private:
  void serve();
  void answer(int fd);

  std::function<std::string()> body_;
  int listen_fd_ = -1;
  std::string address_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace chute::server
