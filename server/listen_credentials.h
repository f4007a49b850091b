// How chuted listens: TLS from --tls-cert/--tls-key, or plain TCP; and the
// rule that tokens never travel over plain TCP beyond this machine.
#pragma once

#include <memory>
#include <string>

#include <grpcpp/security/server_credentials.h>

#include "server/options.h"

namespace chute::server {

// Throws std::runtime_error naming the flag: an unreadable certificate or
// key, a key that does not belong to the certificate, or authentication
// on a non-loopback --listen without TLS.
std::shared_ptr<grpc::ServerCredentials> listen_credentials(const Options& options);

// The rule alone, for another listening address of the daemon (`flag` its
// name, e.g. --http-listen): throws std::runtime_error when tokens would
// travel in clear beyond loopback (no TLS, authentication on, `address` not
// loopback); warns for --insecure-no-auth there.
void require_tls_beyond_loopback(const Options& options, const std::string& flag, const std::string& address);

}  // namespace chute::server
