// The token file: who may use chuted, and as what. One line per token,
// `USER ROLE SHA256HEX`, `#` starts a comment, blank lines are ignored.
// USER is 1-64 of [A-Za-z0-9._-]; ROLE is `user` or `admin`; SHA256HEX is
// the SHA-256 of the token (64 hex digits), so the file holds no secret.
// A user may have several tokens (one line each, same role); a hash may
// appear only once.
#pragma once

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace chute::server {

struct TokenEntry {
  std::string user;
  bool admin = false;
  std::string sha256_hex;  // lower-case
};

// A malformed token file; the message names the file and the line.
class TokenFileError : public std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Parses the text of a token file; `name` is used in messages
// ("NAME:LINE: ..."). Throws TokenFileError.
std::vector<TokenEntry> parse_token_file(std::string_view text, const std::string& name);
// Reads and parses `path`. Throws TokenFileError (also when unreadable).
std::vector<TokenEntry> read_token_file(const std::filesystem::path& path);

// The SHA-256 of a token as the token file holds it (lower-case hex).
std::string token_sha256_hex(std::string_view token);

// The entry whose hash is that of `token`, if any. Every entry is compared
// in full and in constant time, so the time taken says nothing about how
// close a guess came.
std::optional<TokenEntry> find_token(const std::vector<TokenEntry>& entries, std::string_view token);

}  // namespace chute::server
