// SHA-256 of files, for the chunks of FetchResults and for `chute fetch`
// checking what it received.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace chute {

struct FileDigest {
  std::int64_t size = 0;
  std::string sha256_hex;  // lower-case
};

// Throws std::runtime_error when the file cannot be read.
FileDigest sha256_file(const std::filesystem::path& path);

// Incremental: update(), then hex().
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void update(std::string_view data);
  std::string hex();

 private:
  void* ctx_;
};

}  // namespace chute
