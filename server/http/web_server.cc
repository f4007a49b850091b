#include "server/http/web_server.h"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/loopback_address.h"
#include "server/http/http_status.h"
#include "server/http/web_assets.h"

namespace chute::server::http {

namespace {

// Requests that are not streams: the pages' own fetches and scripts'.
constexpr int kRequestThreads = 16;
constexpr time_t kClientTimeoutSeconds = 5;

// Ids as the daemon makes them (jobs: hex; sweeps: "sw-" then hex); any
// other path segment is no page and no endpoint.
constexpr const char* kId = "([A-Za-z0-9-]{1,64})";

// No page loads anything from elsewhere, runs inline script, or may be framed.
const httplib::Headers kPageHeaders = {
    {"Content-Security-Policy",
     "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self'; connect-src 'self'; "
     "base-uri 'none'; form-action 'none'; frame-ancestors 'none'"},
    {"X-Content-Type-Options", "nosniff"},
    {"Referrer-Policy", "no-referrer"},
    {"Cache-Control", "no-store"},
};

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string authorization(const httplib::Request& req) { return req.get_header_value("Authorization"); }

void reply(httplib::Response& res, const Answer& a) {
  res.status = a.status;
  res.set_content(a.json, "application/json");
}

void refuse(httplib::Response& res, grpc::StatusCode code, const std::string& message) {
  reply(res, {http_status_for(code), error_json(grpc::Status(code, message))});
}

// ?after_seq= or Last-Event-ID (what EventSource-like clients send again);
// false when present and not a non-negative integer.
bool after_seq_of(const httplib::Request& req, std::int64_t& after) {
  std::string text = req.get_param_value("after_seq");
  if (text.empty()) text = req.get_header_value("Last-Event-ID");
  after = 0;
  if (text.empty()) return true;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), after);
  return ec == std::errc{} && end == text.data() + text.size() && after >= 0;
}

std::pair<std::string, int> split_listen(const std::string& listen) {
  const auto colon = listen.rfind(':');
  if (colon == std::string::npos) throw std::runtime_error("--http-listen " + listen + ": expected HOST:PORT");
  std::string host = listen.substr(0, colon);
  const std::string port_text = listen.substr(colon + 1);
  int port = -1;
  const auto [end, ec] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (ec != std::errc{} || end != port_text.data() + port_text.size() || port < 0 || port > 65535)
    throw std::runtime_error("--http-listen " + listen + ": the port must be 0 to 65535");
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  return {host, port};
}

// Without tokens nothing but the Host header tells a page of this view
// from a page elsewhere that a browser was made to send here (DNS
// rebinding: an attacker's name resolved to this address), so then only
// the names of this machine's loopback and the --http-listen host are
// served. A request without Host is no browser's.
bool host_allowed(const std::string& host_header, const std::string& listen_host) {
  if (host_header.empty() || is_loopback_address(host_header)) return true;
  std::string host = host_of(host_header), listen = listen_host;
  const auto lower = [](std::string& t) {
    std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
  };
  lower(host);
  lower(listen);
  return host == listen;
}

}  // namespace

WebServer::WebServer(const Options& options, std::shared_ptr<grpc::Channel> channel, std::filesystem::path jobs_dir)
    : api_(std::move(channel), std::move(jobs_dir)), streams_(api_.stub(), kMaxStreams) {
  const auto [host, port] = split_listen(options.http_listen);
  if (options.tls_cert.empty()) {
    server_ = std::make_unique<httplib::Server>();
  } else {
    // The pair was checked by listen_credentials() before the daemon started.
    server_ = std::make_unique<httplib::SSLServer>(options.tls_cert.c_str(), options.tls_key.c_str());
  }
  if (!server_->is_valid())
    throw std::runtime_error("--http-listen: cannot serve TLS with --tls-cert " + options.tls_cert + " and --tls-key " +
                             options.tls_key);
  chart_js_ = read_file(CHUTE_CHART_JS);
  if (chart_js_.empty())
    spdlog::warn("{} is missing (Debian package libjs-chart.js): the web view shows no plots", CHUTE_CHART_JS);

  server_->new_task_queue = [] { return new httplib::ThreadPool(kMaxStreams + kRequestThreads); };
  server_->set_payload_max_length(kMaxBodyBytes);
  server_->set_read_timeout(kClientTimeoutSeconds, 0);
  server_->set_write_timeout(kClientTimeoutSeconds, 0);
  server_->set_keep_alive_timeout(kClientTimeoutSeconds);
  server_->set_default_headers(kPageHeaders);
  if (options.insecure_no_auth)
    server_->set_pre_routing_handler([listen_host = host](const httplib::Request& req, httplib::Response& res) {
      const std::string h = req.get_header_value("Host");
      if (host_allowed(h, listen_host)) return httplib::Server::HandlerResponse::Unhandled;
      refuse(res, grpc::StatusCode::PERMISSION_DENIED,
             "Host " + h + " is not this server: without tokens (--insecure-no-auth) the view answers only to "
             "loopback names and the --http-listen host");
      return httplib::Server::HandlerResponse::Handled;
    });
  add_routes();

  int bound = port;
  if (port == 0) bound = server_->bind_to_any_port(host);
  else if (!server_->bind_to_port(host, port)) bound = -1;
  if (bound <= 0)
    throw std::runtime_error("--http-listen " + options.http_listen + ": cannot listen (port in use, or the address "
                             "is not this machine's)");
  address_ = options.http_listen.substr(0, options.http_listen.rfind(':')) + ":" + std::to_string(bound);
  thread_ = std::thread([this] { server_->listen_after_bind(); });
}

WebServer::~WebServer() { stop(); }

void WebServer::stop() {
  streams_.stop();
  if (server_) server_->stop();
  if (thread_.joinable()) thread_.join();
}

void WebServer::add_routes() {
  auto& s = *server_;
  // Pages: one document; its script draws the page the path names.
  const auto page = [](const httplib::Request&, httplib::Response& res) {
    const Asset* a = find_asset("/index.html");
    res.set_content(a->body.data(), a->body.size(), a->content_type);
  };
  s.Get("/", page);
  s.Get(std::string("/jobs/") + kId, page);
  s.Get(std::string("/sweeps/") + kId, page);
  s.Get("/static/chart.js", [this](const httplib::Request&, httplib::Response& res) {
    if (chart_js_.empty()) return refuse(res, grpc::StatusCode::NOT_FOUND, "Chart.js is not installed");
    res.set_content(chart_js_, "text/javascript");
  });
  s.Get(R"(/static/([a-z]+\.(js|css)))", [](const httplib::Request& req, httplib::Response& res) {
    // Appended, not "/" + str: GCC 12 warns falsely (-Wrestrict) on the latter.
    std::string name = "/";
    name += req.matches[1].str();
    const Asset* a = find_asset(name);
    if (!a) return refuse(res, grpc::StatusCode::NOT_FOUND, "no such file");
    res.set_content(a->body.data(), a->body.size(), a->content_type);
  });

  s.Get("/api/status", [this](const httplib::Request& req, httplib::Response& res) {
    reply(res, api_.server_status(authorization(req)));
  });
  s.Get("/api/jobs", [this](const httplib::Request& req, httplib::Response& res) {
    JobFilter f;
    for (auto [it, end] = req.params.equal_range("state"); it != end; ++it) f.states.push_back(it->second);
    f.owner = req.get_param_value("owner");
    f.sweep_id = req.get_param_value("sweep_id");
    reply(res, api_.list_jobs(authorization(req), f));
  });
  s.Get("/api/sweeps", [this](const httplib::Request& req, httplib::Response& res) {
    reply(res, api_.list_sweeps(authorization(req)));
  });
  s.Get(std::string("/api/jobs/") + kId, [this](const httplib::Request& req, httplib::Response& res) {
    reply(res, api_.job(authorization(req), req.matches[1]));
  });
  s.Get(std::string("/api/sweeps/") + kId, [this](const httplib::Request& req, httplib::Response& res) {
    reply(res, api_.sweep(authorization(req), req.matches[1]));
  });
  s.Get(std::string("/api/jobs/") + kId + "/profiles", [this](const httplib::Request& req, httplib::Response& res) {
    reply(res, api_.profiles(authorization(req), req.matches[1]));
  });
  s.Get(std::string("/api/jobs/") + kId + "/events", [this](const httplib::Request& req, httplib::Response& res) {
    std::int64_t after = 0;
    if (!after_seq_of(req, after))
      return refuse(res, grpc::StatusCode::INVALID_ARGUMENT, "after_seq must be a non-negative integer");
    reply(res, api_.events(authorization(req), req.matches[1], after));
  });
  s.Get(std::string("/api/jobs/") + kId + "/watch", [this](const httplib::Request& req, httplib::Response& res) {
    std::int64_t after = 0;
    if (!after_seq_of(req, after))
      return refuse(res, grpc::StatusCode::INVALID_ARGUMENT,
                    "after_seq (or Last-Event-ID) must be a non-negative integer");
    Answer refusal;
    std::shared_ptr<OpenStream> stream = streams_.open(authorization(req), req.matches[1], after, refusal);
    if (!stream) return reply(res, refusal);
    res.set_header("X-Accel-Buffering", "no");
    res.set_chunked_content_provider("text/event-stream", [stream](std::size_t, httplib::DataSink& sink) {
      return stream->pump(sink);
    });
  });

  // The view changes nothing: every other method is refused.
  const auto read_only = [](const httplib::Request&, httplib::Response& res) {
    res.set_header("Allow", "GET");
    res.status = 405;
    res.set_content(R"({"code":"METHOD_NOT_ALLOWED","error":"the web view is read-only: GET only"})",
                    "application/json");
  };
  s.Post(".*", read_only);
  s.Put(".*", read_only);
  s.Patch(".*", read_only);
  s.Delete(".*", read_only);
  s.Options(".*", read_only);

  // Unknown paths, and what httplib itself refuses (oversized, malformed):
  // a short JSON body, never an echo of the request.
  s.set_error_handler(httplib::Server::HandlerWithResponse(
      [](const httplib::Request&, httplib::Response& res) -> httplib::Server::HandlerResponse {
    if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    const char* what = res.status == 404   ? R"({"code":"NOT_FOUND","error":"no such page or endpoint"})"
                       : res.status == 413 ? R"({"code":"PAYLOAD_TOO_LARGE","error":"request too large"})"
                                           : R"({"code":"BAD_REQUEST","error":"request refused"})";
    res.set_content(what, "application/json");
    return httplib::Server::HandlerResponse::Handled;
  }));
  // (The request's path is the client's text: it stays out of the log.)
  s.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr e) {
    try {
      std::rethrow_exception(e);
    } catch (const std::exception& x) {
      spdlog::error("web view: a request failed: {}", x.what());
    } catch (...) {
      spdlog::error("web view: a request failed");
    }
    res.status = 500;
    res.set_content(R"({"code":"INTERNAL","error":"internal error"})", "application/json");
  });
}

}  // namespace chute::server::http
