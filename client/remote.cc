#include "client/remote.h"

#include <google/protobuf/util/json_util.h>
#include <grpc/support/log.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>

#include "client/client_config.h"
#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/terminal_text.h"
#include "client/usage_error.h"
#include "common/loopback_address.h"

namespace chute::cli {

const char* const kRemoteFlagsUsage =
    "  --server HOST:PORT  the daemon (default $CHUTE_SERVER, else the config file,\n"
    "                      else 127.0.0.1:50551)\n"
    "  --token TOKEN       who you are to chuted (default $CHUTE_TOKEN, else the\n"
    "                      config file); sent only over TLS or to loopback\n"
    "  --tls-ca FILE       connect with TLS, trusting the CA in FILE (PEM; default\n"
    "                      $CHUTE_TLS_CA, else the config file)\n"
    "  (config file: $XDG_CONFIG_HOME/chute/config or ~/.config/chute/config, mode 0600,\n"
    "   lines 'server = HOST:PORT', 'token = TOKEN', 'tls_ca = FILE')\n"
    "  --json              machine-readable output on stdout, one JSON object a line\n"
    "  --timeout SECONDS   deadline of each call (default 10)\n";

std::optional<int> parse_remote_command(const std::vector<std::string>& args, const char* usage,
                                        RemoteOptions& ro, const std::function<void()>& parse_rest) {
  try {
    ro = parse_remote_options(args);
    if (parse_rest) parse_rest();
  } catch (const UsageError& e) {
    print_error(e.what());
    return kExitUsage;
  }
  if (ro.help) {
    std::fputs(usage, stdout);
    std::fputs(kRemoteFlagsUsage, stdout);
    return kExitOk;
  }
  return std::nullopt;
}

namespace {

std::optional<std::string> env(const char* name) {
  if (const char* v = std::getenv(name); v && *v) return std::string(v);
  return std::nullopt;
}

}  // namespace

RemoteOptions parse_remote_options(const std::vector<std::string>& args) {
  RemoteOptions o;
  std::optional<std::string> server, token, tls_ca;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&](const std::string& flag) {
      if (i + 1 >= args.size()) throw UsageError(flag + " needs a value");
      return args[++i];
    };
    if (a == "--server") server = value(a);
    else if (a.rfind("--server=", 0) == 0) server = a.substr(9);
    else if (a == "--token") token = value(a);
    else if (a.rfind("--token=", 0) == 0) token = a.substr(8);
    else if (a == "--tls-ca") tls_ca = value(a);
    else if (a.rfind("--tls-ca=", 0) == 0) tls_ca = a.substr(9);
    else if (a == "--json") o.json = true;
    else if (a == "-h" || a == "--help") o.help = true;
    else if (a == "--timeout" || a.rfind("--timeout=", 0) == 0) {
      const std::string v = a == "--timeout" ? value(a) : a.substr(10);
      char* end = nullptr;
      o.timeout_seconds = std::strtod(v.c_str(), &end);
      if (v.empty() || *end || !(o.timeout_seconds > 0)) throw UsageError("--timeout " + v + ": expected seconds > 0");
    } else o.rest.push_back(a);
  }
  if (o.help) return o;
  // Flag, else variable, else config file.
  if (!server) server = env("CHUTE_SERVER");
  if (!token) token = env("CHUTE_TOKEN");
  if (!tls_ca) tls_ca = env("CHUTE_TLS_CA");
  if (!server || !token || !tls_ca) {
    const ClientConfig config = read_client_config();
    o.config_path = config.path;
    if (!server) server = config.server;
    if (!token) token = config.token;
    if (!tls_ca) tls_ca = config.tls_ca;
  }
  o.server = server.value_or(kDefaultServer);
  o.token = token.value_or("");
  o.tls_ca = tls_ca.value_or("");
  if (o.server.empty()) throw UsageError("--server is empty");
  for (char c : o.token)
    if (c < 0x21 || c > 0x7e) throw UsageError("the token holds a space or a character that is not printable ASCII");
  if (!o.tls_ca.empty()) {
    std::ifstream in(o.tls_ca, std::ios::binary);
    if (!in) throw UsageError("--tls-ca " + o.tls_ca + ": cannot read: " + std::strerror(errno));
    std::ostringstream pem;
    pem << in.rdbuf();
    o.tls_ca_pem = pem.str();
    if (o.tls_ca_pem.find("-----BEGIN CERTIFICATE-----") == std::string::npos)
      throw UsageError("--tls-ca " + o.tls_ca + ": not a PEM certificate");
  } else if (!o.token.empty() && !chute::is_loopback_address(o.server)) {
    // A token in clear over the network is as good as published.
    throw UsageError("refusing to send the token to " + o.server +
                     " over plain TCP: give --tls-ca CA.pem (the CA of chuted's --tls-cert), or reach chuted on "
                     "loopback (ssh -L 50551:127.0.0.1:50551 HOST, then --server 127.0.0.1:50551)");
  }
  return o;
}

namespace {

std::shared_ptr<grpc::ChannelCredentials> channel_credentials(const RemoteOptions& o) {
  if (o.tls_ca_pem.empty()) return grpc::InsecureChannelCredentials();
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = o.tls_ca_pem;
  return grpc::SslCredentials(ssl);
}

// gRPC's own log lines (a failed TLS handshake, say) would break the rule
// of one error line on stderr; fail() says what went wrong. GRPC_VERBOSITY
// or GRPC_TRACE brings them back for debugging.
void quiet_grpc_log(gpr_log_func_args*) {}

std::string token_sources(const RemoteOptions& o) {
  return "set --token, CHUTE_TOKEN or 'token = ...' in " +
         (o.config_path.empty() ? client_config_path() : o.config_path);
}

}  // namespace

Remote::Remote(const RemoteOptions& options)
    : options_(options),
      channel_(grpc::CreateChannel(options.server, channel_credentials(options))),
      stub_(v1::ChuteService::NewStub(channel_)) {
  // Before the first call, which is when gRPC would log.
  if (!std::getenv("GRPC_VERBOSITY") && !std::getenv("GRPC_TRACE")) gpr_set_log_function(quiet_grpc_log);
}

std::unique_ptr<grpc::ClientContext> Remote::context(double seconds) const {
  auto ctx = std::make_unique<grpc::ClientContext>();
  const double s = seconds > 0 ? seconds : options_.timeout_seconds;
  ctx->set_deadline(std::chrono::system_clock::now() +
                    std::chrono::milliseconds(static_cast<long long>(s * 1000)));
  // Every call is made with a context from here, so the token goes with each.
  if (!options_.token.empty()) ctx->AddMetadata("authorization", "Bearer " + options_.token);
  return ctx;
}

int Remote::fail(const grpc::Status& status, const std::string& raw_what) const {
  // Both may hold what the daemon (or a job id given by hand) said: escaped
  // and cut, as every daemon-supplied string.
  const std::string what = printable(raw_what);
  const std::string message = printable(status.error_message(), kMaxErrorEcho);
  switch (status.error_code()) {
    case grpc::StatusCode::UNAVAILABLE: {
      const std::string& m = message;
      if (m.find("shutting down") != std::string::npos)
        print_error(what + ": " + m);
      else if (!options_.tls_ca.empty() &&
               (m.find("andshake") != std::string::npos || m.find("SSL") != std::string::npos ||
                m.find("ertificate") != std::string::npos))
        print_error("TLS with chuted at " + options_.server + " failed (" + m + "): is --tls-ca " + options_.tls_ca +
                    " the CA that signed chuted's --tls-cert, and does that certificate name the host of --server?");
      else if (!options_.tls_ca.empty())
        print_error("cannot reach chuted at " + options_.server + " over TLS (" + m +
                    "); is it running, and does it serve TLS (--tls-cert)? (without --tls-ca, plain TCP)");
      else
        print_error("cannot reach chuted at " + options_.server + " (" + m +
                    "); is it running? (--server or CHUTE_SERVER choose another; if chuted serves TLS, give "
                    "--tls-ca CA.pem)");
      return kExitFailure;
    }
    case grpc::StatusCode::UNAUTHENTICATED:
      if (options_.token.empty())
        print_error(what + ": chuted wants a token (UNAUTHENTICATED: " + message + "): " +
                    token_sources(options_));
      else
        print_error(what + ": the server rejected the token (UNAUTHENTICATED: " + message +
                    "): check --token, CHUTE_TOKEN or the config file, or ask chuted's admin for a token");
      return kExitFailure;
    case grpc::StatusCode::PERMISSION_DENIED:
      print_error(what + ": permission denied (" + message + ")");
      return kExitFailure;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      print_error(what + ": no answer from chuted at " + options_.server + " within the deadline");
      return kExitFailure;
    case grpc::StatusCode::INVALID_ARGUMENT:
      print_error(what + ": " + message);
      return kExitUsage;
    default:
      print_error(what + ": " + message);
      return kExitFailure;
  }
}

std::string to_json(const google::protobuf::Message& message) {
  std::string out;
  google::protobuf::util::JsonPrintOptions po;
  po.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(message, &out, po);
  return out;
}

std::int64_t now_unix_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string state_text(v1::Job::State state) { return v1::Job::State_Name(state); }

}  // namespace chute::cli
