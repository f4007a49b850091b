// A throw-away certificate authority for the TLS tests, made with the
// `openssl` program: a CA, a server certificate it signs for 127.0.0.1 and
// localhost, and a second, unrelated CA (the wrong one to trust).
#pragma once

#include <filesystem>

namespace chute::test_support {

struct TestCerts {
  std::filesystem::path ca;           // ca.pem: the CA that signed server.pem
  std::filesystem::path server_cert;  // server.pem: SAN IP:127.0.0.1, DNS:localhost
  std::filesystem::path server_key;   // server.key
  std::filesystem::path other_ca;     // other-ca.pem: a CA that signed nothing here
};

// Writes the files into `dir` (which must exist). Throws std::runtime_error
// with openssl's stderr when a step fails.
TestCerts make_test_certs(const std::filesystem::path& dir);

}  // namespace chute::test_support
