#include "tests/test_certs.h"

#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/subprocess.h"

namespace chute::test_support {

namespace fs = std::filesystem;

namespace {

void openssl(std::vector<std::string> args) {
  args.insert(args.begin(), OPENSSL_BIN);
  const auto r = run_process(args, 60);
  if (r.exit_status != 0) throw std::runtime_error("openssl " + args.at(1) + " failed: " + r.err);
}

// P-256 keys: quick to make, and every TLS stack takes them.
const std::vector<std::string> kNewKey = {"-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"};

void self_signed_ca(const fs::path& dir, const std::string& name) {
  std::vector<std::string> args = {"req", "-x509"};
  args.insert(args.end(), kNewKey.begin(), kNewKey.end());
  args.insert(args.end(), {"-keyout", (dir / (name + ".key")).string(), "-out", (dir / (name + ".pem")).string(),
                           "-days", "2", "-subj", "/CN=chute test " + name});
  openssl(args);
}

}  // namespace

TestCerts make_test_certs(const fs::path& dir) {
  TestCerts c{dir / "ca.pem", dir / "server.pem", dir / "server.key", dir / "other-ca.pem"};
  self_signed_ca(dir, "ca");
  self_signed_ca(dir, "other-ca");
  std::vector<std::string> csr = {"req"};
  csr.insert(csr.end(), kNewKey.begin(), kNewKey.end());
  csr.insert(csr.end(), {"-keyout", c.server_key.string(), "-out", (dir / "server.csr").string(), "-subj",
                         "/CN=localhost"});
  openssl(csr);
  std::ofstream(dir / "server.ext") << "subjectAltName = IP:127.0.0.1, DNS:localhost\n"
                                    << "extendedKeyUsage = serverAuth\n";
  openssl({"x509", "-req", "-in", (dir / "server.csr").string(), "-CA", c.ca.string(), "-CAkey",
           (dir / "ca.key").string(), "-CAcreateserial", "-out", c.server_cert.string(), "-days", "2", "-extfile",
           (dir / "server.ext").string()});
  return c;
}

}  // namespace chute::test_support
