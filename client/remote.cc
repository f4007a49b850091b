#include "client/remote.h"

#include <google/protobuf/util/json_util.h>

#include <chrono>
#include <cstdlib>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/run_options.h"

namespace chute::cli {

const char* const kRemoteFlagsUsage =
    "  --server HOST:PORT  the daemon (default $CHUTE_SERVER, else 127.0.0.1:50551)\n"
    "  --json              machine-readable output on stdout, one JSON object a line\n"
    "  --timeout SECONDS   deadline of each call (default 10)\n";

RemoteOptions parse_remote_options(const std::vector<std::string>& args) {
  RemoteOptions o;
  if (const char* env = std::getenv("CHUTE_SERVER"); env && *env) o.server = env;
  else o.server = kDefaultServer;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&](const std::string& flag) {
      if (i + 1 >= args.size()) throw UsageError(flag + " needs a value");
      return args[++i];
    };
    if (a == "--server") o.server = value(a);
    else if (a.rfind("--server=", 0) == 0) o.server = a.substr(9);
    else if (a == "--json") o.json = true;
    else if (a == "-h" || a == "--help") o.help = true;
    else if (a == "--timeout" || a.rfind("--timeout=", 0) == 0) {
      const std::string v = a == "--timeout" ? value(a) : a.substr(10);
      char* end = nullptr;
      o.timeout_seconds = std::strtod(v.c_str(), &end);
      if (v.empty() || *end || !(o.timeout_seconds > 0)) throw UsageError("--timeout " + v + ": expected seconds > 0");
    } else o.rest.push_back(a);
  }
  return o;
}

Remote::Remote(const RemoteOptions& options)
    : options_(options),
      channel_(grpc::CreateChannel(options.server, grpc::InsecureChannelCredentials())),
      stub_(v1::ChuteService::NewStub(channel_)) {}

std::unique_ptr<grpc::ClientContext> Remote::context(double seconds) const {
  auto ctx = std::make_unique<grpc::ClientContext>();
  const double s = seconds > 0 ? seconds : options_.timeout_seconds;
  ctx->set_deadline(std::chrono::system_clock::now() +
                    std::chrono::milliseconds(static_cast<long long>(s * 1000)));
  return ctx;
}

int Remote::fail(const grpc::Status& status, const std::string& what) const {
  switch (status.error_code()) {
    case grpc::StatusCode::UNAVAILABLE:
      if (status.error_message().find("shutting down") != std::string::npos)
        print_error(what + ": " + status.error_message());
      else
        print_error("cannot reach chuted at " + options_.server + " (" + status.error_message() +
                    "); is it running? (--server or CHUTE_SERVER choose another)");
      return kExitFailure;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      print_error(what + ": no answer from chuted at " + options_.server + " within the deadline");
      return kExitFailure;
    case grpc::StatusCode::INVALID_ARGUMENT:
      print_error(what + ": " + status.error_message());
      return kExitUsage;
    default:
      print_error(what + ": " + status.error_message());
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

std::string state_text(v1::Job::State state) { return v1::Job::State_Name(state); }

bool is_terminal_state(v1::Job::State s) {
  return s == v1::Job::SUCCEEDED || s == v1::Job::FAILED || s == v1::Job::CANCELLED;
}

}  // namespace chute::cli
