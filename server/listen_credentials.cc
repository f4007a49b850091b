#include "server/listen_credentials.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/x509.h>
#include <spdlog/spdlog.h>

#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "common/loopback_address.h"

namespace chute::server {

namespace {

std::string read_pem(const std::string& flag, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(flag + " " + path + ": cannot read");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// gRPC would only say that it cannot listen; this says which file is wrong.
void check_pair(const Options& o, const std::string& cert_pem, const std::string& key_pem) {
  std::unique_ptr<BIO, decltype(&BIO_free)> cert_bio(BIO_new_mem_buf(cert_pem.data(), static_cast<int>(cert_pem.size())),
                                                     BIO_free);
  std::unique_ptr<X509, decltype(&X509_free)> cert(PEM_read_bio_X509(cert_bio.get(), nullptr, nullptr, nullptr),
                                                   X509_free);
  if (!cert) throw std::runtime_error("--tls-cert " + o.tls_cert + ": not a PEM certificate");
  std::unique_ptr<BIO, decltype(&BIO_free)> key_bio(BIO_new_mem_buf(key_pem.data(), static_cast<int>(key_pem.size())),
                                                    BIO_free);
  std::unique_ptr<EVP_PKEY, decltype(&EVP_PKEY_free)> key(
      PEM_read_bio_PrivateKey(key_bio.get(), nullptr, nullptr, nullptr), EVP_PKEY_free);
  ERR_clear_error();
  if (!key) throw std::runtime_error("--tls-key " + o.tls_key + ": not an unencrypted PEM private key");
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    ERR_clear_error();
    throw std::runtime_error("--tls-key " + o.tls_key + " is not the key of --tls-cert " + o.tls_cert);
  }
}

}  // namespace

std::shared_ptr<grpc::ServerCredentials> listen_credentials(const Options& o) {
  if (!o.tls_cert.empty()) {
    grpc::SslServerCredentialsOptions ssl;
    grpc::SslServerCredentialsOptions::PemKeyCertPair pair;
    pair.cert_chain = read_pem("--tls-cert", o.tls_cert);
    pair.private_key = read_pem("--tls-key", o.tls_key);
    check_pair(o, pair.cert_chain, pair.private_key);
    ssl.pem_key_cert_pairs.push_back(std::move(pair));
    return grpc::SslServerCredentials(ssl);
  }
  require_tls_beyond_loopback(o, "--listen", o.listen);
  return grpc::InsecureServerCredentials();
}

void require_tls_beyond_loopback(const Options& o, const std::string& flag, const std::string& address) {
  if (!o.tls_cert.empty() || is_loopback_address(address)) return;
  if (!o.insecure_no_auth)
    throw std::runtime_error(flag + " " + address +
                             " is not a loopback address, and tokens must not cross the network in clear: give "
                             "--tls-cert and --tls-key, or listen on 127.0.0.1 (behind an SSH tunnel)");
  spdlog::warn("*** --insecure-no-auth on {} without TLS: anyone who can reach this address can {} every job ***",
               address, flag == "--listen" ? "run, cancel and fetch" : "see");
}

}  // namespace chute::server
