#include "server/token_file.h"

#include <openssl/crypto.h>

#include <cctype>
#include <fstream>
#include <map>
#include <sstream>

#include "common/sha256.h"

namespace chute::server {

namespace {

bool valid_user(const std::string& u) {
  if (u.empty() || u.size() > 64) return false;
  for (char c : u)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-')) return false;
  return true;
}

bool valid_hex64(std::string& h) {
  if (h.size() != 64) return false;
  for (char& c : h) {
    if (!std::isxdigit(static_cast<unsigned char>(c))) return false;
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return true;
}

}  // namespace

std::vector<TokenEntry> parse_token_file(std::string_view text, const std::string& name) {
  std::vector<TokenEntry> entries;
  std::map<std::string, bool> role_of;    // user -> admin, to catch a user given two roles
  std::map<std::string, int> line_of;     // hash -> line, to catch a token given twice
  std::istringstream in{std::string(text)};
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::string where = name + ":" + std::to_string(number) + ": ";
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream words(line);
    std::vector<std::string> w;
    for (std::string word; words >> word;) w.push_back(word);
    if (w.empty()) continue;
    if (w.size() != 3)
      throw TokenFileError(where + "expected 'USER ROLE SHA256HEX', got " + std::to_string(w.size()) + " field(s)");
    TokenEntry e;
    e.user = w[0];
    if (!valid_user(e.user))
      throw TokenFileError(where + "user '" + e.user + "': allowed 1-64 of A-Z a-z 0-9 . _ -");
    if (w[1] == "admin") e.admin = true;
    else if (w[1] != "user") throw TokenFileError(where + "role '" + w[1] + "': allowed 'user' or 'admin'");
    e.sha256_hex = w[2];
    if (!valid_hex64(e.sha256_hex))
      throw TokenFileError(where + "'" + w[2] +
                           "' is not a SHA-256 (64 hex digits; make one with chuted --hash-token)");
    if (auto [it, fresh] = role_of.emplace(e.user, e.admin); !fresh && it->second != e.admin)
      throw TokenFileError(where + "user '" + e.user + "' has another role on an earlier line");
    if (auto [it, fresh] = line_of.emplace(e.sha256_hex, number); !fresh)
      throw TokenFileError(where + "the same token hash as line " + std::to_string(it->second));
    entries.push_back(std::move(e));
  }
  return entries;
}

std::vector<TokenEntry> read_token_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw TokenFileError(path.string() + ": cannot read the token file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw TokenFileError(path.string() + ": read error");
  return parse_token_file(text.str(), path.string());
}

std::string token_sha256_hex(std::string_view token) {
  Sha256 h;
  h.update(token);
  return h.hex();
}

std::optional<TokenEntry> find_token(const std::vector<TokenEntry>& entries, std::string_view token) {
  const std::string want = token_sha256_hex(token);
  const TokenEntry* found = nullptr;
  for (const auto& e : entries)
    // No early exit: every entry costs the same whether or not it matches.
    if (e.sha256_hex.size() == want.size() && CRYPTO_memcmp(e.sha256_hex.data(), want.data(), want.size()) == 0)
      found = &e;
  if (!found) return std::nullopt;
  return *found;
}

}  // namespace chute::server
