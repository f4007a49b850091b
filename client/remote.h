// What every command that talks to chuted shares: the --server, --token,
// --tls-ca, --json and --timeout flags (and their variables and config
// file), the channel, per-call deadlines and the token, and one-line errors.
#pragma once

#include <grpcpp/grpcpp.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "chute/v1/chute_service.grpc.pb.h"

namespace chute::cli {

inline constexpr const char* kDefaultServer = "127.0.0.1:50551";

// Each of server, token and tls_ca comes from its flag, else its variable
// (CHUTE_SERVER, CHUTE_TOKEN, CHUTE_TLS_CA), else the config file
// (client_config.h).
struct RemoteOptions {
  std::string server;            // --server, else kDefaultServer
  std::string token;             // --token: sent as 'authorization: Bearer TOKEN'; "" sends none
  std::string tls_ca;            // --tls-ca: PEM file of the CA; "" is plain TCP
  std::string tls_ca_pem;        // its contents
  std::string config_path;       // the config file read, if any (for messages)
  bool json = false;             // --json: machine-readable output on stdout
  double timeout_seconds = 10;   // --timeout: deadline of each unary call
  bool help = false;
  std::vector<std::string> rest;  // what the command itself parses
};

// Takes --server, --token, --tls-ca, --json, --timeout and --help out of
// `args`, then fills in the variables and the config file. Throws
// UsageError: a bad flag, a bad config file, an unreadable CA file, or a
// token that would go over plain TCP to a server other than loopback.
RemoteOptions parse_remote_options(const std::vector<std::string>& args);
extern const char* const kRemoteFlagsUsage;

// The arguments of a remote command: the remote flags into `ro`, then what
// the command itself takes from ro.rest by `parse_rest` (which throws
// UsageError; it runs with --help too). Returns the exit status when the
// command ends here: a usage error printed (kExitUsage), or --help printed
// as `usage` and the remote flags (kExitOk); nullopt to go on.
std::optional<int> parse_remote_command(const std::vector<std::string>& args, const char* usage,
                                        RemoteOptions& ro,
                                        const std::function<void()>& parse_rest = {});

class Remote {
 public:
  explicit Remote(const RemoteOptions& options);
  v1::ChuteService::Stub& stub() { return *stub_; }
  // A context whose deadline is `seconds` from now (default: --timeout).
  std::unique_ptr<grpc::ClientContext> context(double seconds = 0) const;
  const RemoteOptions& options() const { return options_; }
  // Prints the one-line error for a failed call; returns the exit status.
  int fail(const grpc::Status& status, const std::string& what) const;

 private:
  RemoteOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::ChuteService::Stub> stub_;
};

// Protobuf JSON on one line, with the .proto field names.
std::string to_json(const google::protobuf::Message& message);
// "QUEUED", "RUNNING", ...
std::string state_text(v1::Job::State state);
// The wall clock as the daemon's timestamps count it.
std::int64_t now_unix_ms();

}  // namespace chute::cli
