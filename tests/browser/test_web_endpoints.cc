// chuted --http-listen without a browser: a real daemon with two users on
// real ports, spoken to with cpp-httplib's client. Every HTTP status the
// view gives (README "Watching in the browser"), the event stream and its
// resumption, TLS, the loopback rule, and requests that must be refused
// without harm.
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/chuted_harness.h"
#include "tests/service_specs.h"
#include "tests/temp_dir.h"
#include "tests/test_files.h"
#include "tests/test_certs.h"
#include "tests/test_users.h"

namespace chute {
namespace {

using namespace test_support;
namespace fs = std::filesystem;



// HOST:PORT from DATA_DIR/http.addr.
std::pair<std::string, int> http_address(const fs::path& data) {
  std::string text = read_text(data / "http.addr");
  while (!text.empty() && text.back() == '\n') text.pop_back();
  const auto colon = text.rfind(':');
  return {text.substr(0, colon), std::stoi(text.substr(colon + 1))};
}

httplib::Headers bearer(const TestUser& u) { return {{"Authorization", "Bearer " + u.token}}; }

// Two users' daemon with the web view; a client for it.
struct View {
  explicit View(const TempDir& dir, std::vector<std::string> flags = {})
      : data(dir / "data"), daemon(data, with_http(std::move(flags)), with_tokens({kAlice, kBob, kRoot})),
        client(http_address(data).first, http_address(data).second) {
    client.set_read_timeout(30, 0);
  }
  static std::vector<std::string> with_http(std::vector<std::string> flags) {
    flags.insert(flags.end(), {"--http-listen", "127.0.0.1:0"});
    return flags;
  }
  fs::path data;
  Chuted daemon;
  httplib::Client client;
};

// The raw answer to bytes sent on a fresh connection (for requests no
// client library would send).
std::string raw_exchange(int port, const std::string& bytes) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return "";
  }
  timeval tv{10, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  // Not shut for writing: httplib drops a half-closed connection unanswered.
  (void)::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
  std::string out;
  char buf[4096];
  // The status line is all a test reads (the connection may stay open).
  for (ssize_t n; out.find("\r\n") == std::string::npos && (n = ::recv(fd, buf, sizeof buf, 0)) > 0;)
    out.append(buf, static_cast<std::size_t>(n));
  ::close(fd);
  return out;
}

// The status of a /watch answer, without reading the stream.
int stream_status(httplib::Client& client, const std::string& path, const httplib::Headers& headers) {
  int status = 0;
  (void)client.Get(
      path, headers,
      [&](const httplib::Response& r) {
        status = r.status;
        return false;
      },
      [](const char*, std::size_t) { return false; });
  return status;
}

TEST(WebEndpoints, TokensOwnershipAndEveryStatusCode) {
  TempDir dir;
  // One worker busy with bob's slow job: alice's stays queued.
  View v(dir, {"--workers", "1"});
  auto bob = v.daemon.stub_for(kBob.token);
  auto alice = v.daemon.stub_for(kAlice.token);
  v1::Job bobs, alices;
  ASSERT_TRUE(submit(*bob, slow_spec(), &bobs).ok());
  ASSERT_TRUE(submit(*alice, quick_spec(), &alices).ok());

  // No token, a wrong one, a malformed header: 401, and nothing more said.
  const std::string refused = R"({"code":"UNAUTHENTICATED","error":"unauthenticated"})";
  for (const httplib::Headers& h : {httplib::Headers{}, httplib::Headers{{"Authorization", "Bearer nope"}},
                                    httplib::Headers{{"Authorization", kAlice.token}}}) {
    for (const std::string& path : std::vector<std::string>{"/api/jobs", "/api/status", "/api/sweeps", "/api/jobs/" + alices.id()}) {
      auto r = v.client.Get(path, h);
      ASSERT_TRUE(r) << path;
      EXPECT_EQ(r->status, 401) << path;
      EXPECT_EQ(r->body, refused) << path;
    }
  }

  // Alice's listing holds exactly her job; the admin's both.
  auto r = v.client.Get("/api/jobs", bearer(kAlice));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/json");
  EXPECT_NE(r->body.find("\"id\":\"" + alices.id() + "\""), std::string::npos) << r->body;
  EXPECT_EQ(r->body.find(bobs.id()), std::string::npos) << r->body;
  EXPECT_EQ(r->body.find("\"owner\":\"bob\""), std::string::npos) << r->body;
  r = v.client.Get("/api/jobs", bearer(kRoot));
  ASSERT_TRUE(r);
  EXPECT_NE(r->body.find(bobs.id()), std::string::npos);
  EXPECT_NE(r->body.find(alices.id()), std::string::npos);

  // Her job: 200 with its spec; bob's: 404, exactly as one that does not exist.
  r = v.client.Get("/api/jobs/" + alices.id(), bearer(kAlice));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_NE(r->body.find("\"spec\":{"), std::string::npos);
  EXPECT_NE(r->body.find("\"state\":\"QUEUED\""), std::string::npos) << r->body;
  const auto hidden = v.client.Get("/api/jobs/" + bobs.id(), bearer(kAlice));
  const auto missing = v.client.Get("/api/jobs/0123456789abcdef", bearer(kAlice));
  ASSERT_TRUE(hidden && missing);
  EXPECT_EQ(hidden->status, 404);
  EXPECT_EQ(missing->status, 404);
  EXPECT_EQ(std::regex_replace(hidden->body, std::regex(bobs.id()), "ID"),
            std::regex_replace(missing->body, std::regex("0123456789abcdef"), "ID"));
  for (const std::string& sub : std::vector<std::string>{"/events", "/watch", "/profiles"}) {
    r = v.client.Get("/api/jobs/" + bobs.id() + sub, bearer(kAlice));
    ASSERT_TRUE(r) << sub;
    EXPECT_EQ(r->status, 404) << sub << r->body;
  }
  r = v.client.Get("/api/sweeps/sw-0123", bearer(kAlice));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 404);

  // Bad input: the service's INVALID_ARGUMENT and PERMISSION_DENIED, and the
  // view's own checks, through the one table.
  r = v.client.Get("/api/jobs?state=BOGUS", bearer(kAlice));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_NE(r->body.find("state=BOGUS"), std::string::npos) << r->body;
  r = v.client.Get("/api/jobs?state=STATE_UNSPECIFIED", bearer(kAlice));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400) << r->body;
  r = v.client.Get("/api/jobs?owner=bob", bearer(kAlice));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 403) << r->body;
  r = v.client.Get("/api/jobs/" + alices.id() + "/events?after_seq=-1", bearer(kAlice));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_NE(r->body.find("after_seq"), std::string::npos);
  r = v.client.Get("/api/jobs/" + alices.id() + "/watch", {{"Authorization", "Bearer " + kAlice.token},
                                                           {"Last-Event-ID", "x1"}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  // Profiles exist once a job has succeeded.
  r = v.client.Get("/api/jobs/" + alices.id() + "/profiles", bearer(kAlice));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 409) << r->body;
  EXPECT_NE(r->body.find("FAILED_PRECONDITION"), std::string::npos);

  // Unknown paths, ids that are no ids, and paths that climb.
  for (const std::string& path : std::vector<std::string>{"/nope", "/api", "/api/jobs/a/b", "/api/jobs/%3Cscript%3E", "/jobs/..%2F..%2Fetc",
                                 "/static/../chuted.addr", "/static/chute.js", "/index.html/"}) {
    r = v.client.Get(path, bearer(kAlice));
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 404) << path << ": " << r->body;
    EXPECT_EQ(r->body.find("chuted.addr"), std::string::npos);
  }
  // The view is read-only: 405 for every other method.
  r = v.client.Post("/api/jobs", bearer(kAlice), "{}", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 405);
  EXPECT_EQ(r->get_header_value("Allow"), "GET");
  r = v.client.Delete("/api/jobs/" + alices.id(), bearer(kAlice));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 405);
  EXPECT_EQ(get_job(*alice, alices.id()).state(), v1::Job::QUEUED) << "nothing was cancelled";

  // Oversized and malformed requests are refused and harm nothing.
  r = v.client.Post("/api/jobs", bearer(kAlice), std::string(1 << 20, 'x'), "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 413);
  const auto port = http_address(v.data).second;
  EXPECT_EQ(raw_exchange(port, "GARBAGE\r\n\r\n").rfind("HTTP/1.1 400", 0), 0u);
  EXPECT_EQ(raw_exchange(port, "GET / HTTP/1.1\r\nHost: x\r\nX-Big: " + std::string(64 * 1024, 'a') + "\r\n\r\n")
                .rfind("HTTP/1.1 400", 0),
            0u);
  EXPECT_EQ(raw_exchange(port, std::string("GET /\0 HTTP/1.1\r\n\r\n", 19)).rfind("HTTP/1.1 4", 0), 0u);

  // Still serving: the status, the page, Chart.js from the Debian package.
  r = v.client.Get("/api/status", bearer(kAlice));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_NE(r->body.find("\"version\":"), std::string::npos);
  r = v.client.Get("/");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << "the page itself needs no token (it holds no data)";
  EXPECT_NE(r->get_header_value("Content-Type").find("text/html"), std::string::npos);
  EXPECT_NE(r->get_header_value("Content-Security-Policy").find("default-src 'none'"), std::string::npos);
  EXPECT_EQ(r->get_header_value("X-Content-Type-Options"), "nosniff");
  EXPECT_EQ(r->body.find("http://"), std::string::npos) << "nothing loaded from elsewhere";
  EXPECT_EQ(r->body.find("https://"), std::string::npos);
  for (const std::string& path : std::vector<std::string>{"/jobs/" + alices.id(), "/sweeps/sw-12ab"}) {
    r = v.client.Get(path);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200) << path;
  }
  r = v.client.Get("/static/chart.js");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_NE(r->body.find("Chart.js v"), std::string::npos);
  EXPECT_TRUE(serving(v.daemon.channel()));
  EXPECT_EQ(v.daemon.terminate().exit_status, 0);
  EXPECT_FALSE(fs::exists(v.data / "http.addr")) << "removed at exit, as chuted.addr";
}

// The events so far, the live stream, and a resumed stream missing nothing.
TEST(WebEndpoints, EventsAndTheStreamResumeFromLastEventId) {
  TempDir dir;
  View v(dir, {"--progress-interval", "0.05", "--histogram-interval", "0.2"});
  auto alice = v.daemon.stub_for(kAlice.token);
  v1::Job job;
  ASSERT_TRUE(submit(*alice, settled_spec(), &job).ok());

  // The live stream to its end: seqs 1, 2, ... with the snapshot first.
  std::string stream;
  auto r = v.client.Get("/api/jobs/" + job.id() + "/watch", bearer(kAlice),
                        [&](const char* data, std::size_t n) {
                          stream.append(data, n);
                          return true;
                        });
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "text/event-stream");
  EXPECT_EQ(stream.rfind("event: snapshot\ndata: {", 0), 0u) << stream.substr(0, 200);
  std::vector<long> ids;
  const std::regex id_line("(^|\n)id: ([0-9]+)\nevent: job_event\ndata: \\{\"seq\":\"([0-9]+)\"");
  for (std::sregex_iterator it(stream.begin(), stream.end(), id_line), end; it != end; ++it) {
    EXPECT_EQ((*it)[2], (*it)[3]) << "the SSE id is the event's seq";
    ids.push_back(std::stol((*it)[2]));
  }
  ASSERT_GT(ids.size(), 5u) << stream.substr(0, 500);
  for (std::size_t i = 0; i < ids.size(); ++i) EXPECT_EQ(ids[i], static_cast<long>(i + 1));
  EXPECT_NE(stream.find("\"histogram\":{"), std::string::npos) << "P(tau_c*) reaches the page";
  EXPECT_NE(stream.find("\"omega\":{"), std::string::npos);
  EXPECT_NE(stream.find("\"state\":\"SUCCEEDED\""), std::string::npos);
  EXPECT_NE(stream.find("event: end\ndata: {\"code\":\"OK\""), std::string::npos) << stream.substr(stream.size() - 300);

  // Resumed after event k: exactly the events after it.
  const long k = ids[ids.size() / 2];
  std::string rest;
  r = v.client.Get("/api/jobs/" + job.id() + "/watch",
                   {{"Authorization", "Bearer " + kAlice.token}, {"Last-Event-ID", std::to_string(k)}},
                   [&](const char* data, std::size_t n) {
                     rest.append(data, n);
                     return true;
                   });
  ASSERT_TRUE(r);
  std::vector<long> later;
  for (std::sregex_iterator it(rest.begin(), rest.end(), id_line), end; it != end; ++it)
    later.push_back(std::stol((*it)[2]));
  ASSERT_FALSE(later.empty());
  EXPECT_EQ(later.front(), k + 1);
  EXPECT_EQ(later.back(), ids.back());
  EXPECT_EQ(later.size(), ids.size() - static_cast<std::size_t>(k));

  // The events endpoint: the same events, answered at once (a finished job's
  // stream would end anyway; a running one's is cut at the snapshot).
  r = v.client.Get("/api/jobs/" + job.id() + "/events?after_seq=" + std::to_string(k), bearer(kAlice));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->body.rfind("{\"snapshot\":{", 0), 0u);
  EXPECT_NE(r->body.find("\"events\":[{\"seq\":\"" + std::to_string(k + 1) + "\""), std::string::npos);
  EXPECT_EQ(r->body.find("\"seq\":\"" + std::to_string(k) + "\""), std::string::npos);

  // The depth profiles of the finished job, one value per slab.
  r = v.client.Get("/api/jobs/" + job.id() + "/profiles", bearer(kAlice));
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r->body, m, std::regex("\"z\":\\[([^\\]]*)\\]")));
  const auto slabs = std::count(m[1].first, m[1].second, ',') + 1;
  EXPECT_GT(slabs, 3);
  ASSERT_TRUE(std::regex_search(r->body, m, std::regex("\"vx\":\\[([^\\]]*)\\]")));
  EXPECT_EQ(std::count(m[1].first, m[1].second, ',') + 1, slabs);
  EXPECT_TRUE(std::regex_search(r->body, std::regex("\"rheology\":\\{\"h_d\":[0-9.e+-]+,")) ) << r->body;
  EXPECT_NE(r->body.find("\"gdot_tau_l_mid\":"), std::string::npos);
}

// A running job's events endpoint answers at once with what exists (it does
// not wait for the job); too many streams at once are 429, not a hang.
TEST(WebEndpoints, EventsOfARunningJobAnswerAtOnceAndStreamsAreCapped) {
  TempDir dir;
  View v(dir, {"--progress-interval", "0.05"});
  auto alice = v.daemon.stub_for(kAlice.token);
  v1::Job job;
  ASSERT_TRUE(submit(*alice, slow_spec(), &job).ok());
  ASSERT_TRUE(eventually([&] { return get_job(*alice, job.id()).state() == v1::Job::RUNNING; }));
  const auto t0 = std::chrono::steady_clock::now();
  auto r = v.client.Get("/api/jobs/" + job.id() + "/events", bearer(kAlice));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(10));
  EXPECT_NE(r->body.find("\"state\":\"RUNNING\""), std::string::npos);

  // 64 pages streaming (raw sockets that never read), then one more.
  const auto port = http_address(v.data).second;
  std::vector<int> held;
  const std::string request = "GET /api/jobs/" + job.id() + "/watch HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " +
                              kAlice.token + "\r\n\r\n";
  for (int i = 0; i < 64; ++i) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    ASSERT_EQ(::send(fd, request.data(), request.size(), MSG_NOSIGNAL), static_cast<ssize_t>(request.size()));
    held.push_back(fd);
  }
  bool capped =
      eventually([&] { return stream_status(v.client, "/api/jobs/" + job.id() + "/watch", bearer(kAlice)) == 429; },
                 20);
  EXPECT_TRUE(capped) << "the 65th stream is refused with 429";
  // Ordinary requests still get through beside the streams.
  r = v.client.Get("/api/jobs/" + job.id(), bearer(kAlice));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  for (int fd : held) ::close(fd);
  // Closed pages free their streams (a write to them fails).
  EXPECT_TRUE(eventually(
      [&] { return stream_status(v.client, "/api/jobs/" + job.id() + "/watch", bearer(kAlice)) == 200; }, 30));
  EXPECT_EQ(v.daemon.terminate().exit_status, 0) << "open streams do not hold up the drain";
}

TEST(WebEndpoints, TlsWithTheDaemonsCertificateAndTheLoopbackRule) {
  TempDir dir;
  const auto certs = make_test_certs(dir.path());
  ChutedSecurity tls = with_tokens({kAlice});
  tls.tls_cert = certs.server_cert;
  tls.tls_key = certs.server_key;
  tls.tls_ca = certs.ca;
  const fs::path data = dir / "data";
  Chuted d(data, {"--http-listen", "127.0.0.1:0"}, tls);
  const auto [host, port] = http_address(data);
  httplib::SSLClient client(host, port);
  client.set_ca_cert_path(certs.ca.c_str());
  client.enable_server_certificate_verification(true);
  auto r = client.Get("/api/status", bearer(kAlice));
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->status, 200);
  httplib::Client plain(host, port);
  auto p = plain.Get("/api/status", bearer(kAlice));
  EXPECT_TRUE(!p || p->status >= 400) << "no plain HTTP on a TLS port";
  d.terminate();

  // Tokens in clear beyond loopback: refused before anything is created,
  // naming the flag; with TLS the same address is fine.
  std::ofstream(dir / "tokens") << token_file_text({kAlice});
  auto refused = run_process({CHUTED_BIN, "--data-dir", (dir / "d2").string(), "--listen", "127.0.0.1:0",
                              "--token-file", (dir / "tokens").string(), "--http-listen", "0.0.0.0:0"},
                             30);
  EXPECT_EQ(refused.exit_status, 1);
  EXPECT_NE(refused.err.find("--http-listen 0.0.0.0:0 is not a loopback address"), std::string::npos) << refused.err;
  EXPECT_FALSE(fs::exists(dir / "d2"));
  auto bad = run_process({CHUTED_BIN, "--data-dir", (dir / "d3").string(), "--listen", "127.0.0.1:0",
                          "--token-file", (dir / "tokens").string(), "--http-listen", "127.0.0.1:99999"},
                         30);
  EXPECT_EQ(bad.exit_status, 1);
  EXPECT_NE(bad.err.find("--http-listen 127.0.0.1:99999"), std::string::npos) << bad.err;
}

// Without tokens the Host header is all that tells the view's own pages
// from a page elsewhere whose name was made to resolve here (DNS
// rebinding): such a Host sees nothing; loopback names and the listen
// host are served. With tokens the token guards, whatever the Host.
TEST(WebEndpoints, WithoutTokensOnlyThisServersNamesAreServed) {
  TempDir dir;
  const fs::path data = dir / "data";
  {
    Chuted open_daemon(data, {"--http-listen", "127.0.0.1:0"});  // no users: --insecure-no-auth
    const auto [host, port] = http_address(data);
    httplib::Client client(host, port);
    for (const std::string& foreign : {std::string("rebind.example:") + std::to_string(port),
                                       std::string("rebind.example"), std::string("127.0.0.1.rebind.example")}) {
      for (const char* path : {"/", "/api/jobs", "/api/status", "/static/app.js"}) {
        auto r = client.Get(path, {{"Host", foreign}});
        ASSERT_TRUE(r) << path;
        EXPECT_EQ(r->status, 403) << foreign << " " << path;
        EXPECT_EQ(r->body.find("\"jobs\""), std::string::npos) << r->body;
        EXPECT_EQ(r->body.find("<html"), std::string::npos) << r->body;
      }
    }
    for (const std::string& own : {"127.0.0.1:" + std::to_string(port), std::string("localhost:9000"),
                                   std::string("LOCALHOST"), std::string("[::1]:8080")}) {
      auto r = client.Get("/api/status", {{"Host", own}});
      ASSERT_TRUE(r) << own;
      EXPECT_EQ(r->status, 200) << own << ": " << r->body;
    }
    open_daemon.terminate();
  }
  const TempDir other;
  View v(other);
  auto r = v.client.Get("/api/status", {{"Host", "rebind.example"}, {"Authorization", "Bearer " + kAlice.token}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
}

}  // namespace
}  // namespace chute
