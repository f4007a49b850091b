#include "client/client_config.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "client/usage_error.h"

namespace chute::cli {

namespace fs = std::filesystem;

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

}  // namespace

std::string client_config_path() {
  if (const char* xdg = std::getenv("XDG_CONFIG_HOME"); xdg && *xdg == '/')
    return (fs::path(xdg) / "chute" / "config").string();
  if (const char* home = std::getenv("HOME"); home && *home)
    return (fs::path(home) / ".config" / "chute" / "config").string();
  return "";
}

ClientConfig read_client_config() {
  ClientConfig c;
  const std::string path = client_config_path();
  struct stat st {};
  if (path.empty() || stat(path.c_str(), &st) != 0) {
    if (!path.empty() && errno != ENOENT)
      throw UsageError(path + ": cannot read: " + std::strerror(errno));
    return c;
  }
  if ((st.st_mode & 077) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    throw UsageError(path + " has mode " + mode +
                     ", open to group or others, and may hold a token: chmod 600 " + path);
  }
  std::ifstream in(path);
  if (!in) throw UsageError(path + ": cannot read: " + std::strerror(errno));
  c.path = path;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const auto eq = t.find('=');
    const std::string where = path + ":" + std::to_string(number) + ": ";
    if (eq == std::string::npos) throw UsageError(where + "expected 'key = value' (keys: server, token, tls_ca)");
    const std::string key = trim(t.substr(0, eq)), value = trim(t.substr(eq + 1));
    if (value.empty()) throw UsageError(where + key + " has no value");
    if (key == "server") c.server = value;
    else if (key == "token") c.token = value;
    else if (key == "tls_ca") {
      fs::path ca = value;
      c.tls_ca = (ca.is_relative() ? fs::path(path).parent_path() / ca : ca).string();
    } else throw UsageError(where + "unknown key '" + key + "' (keys: server, token, tls_ca)");
  }
  return c;
}

}  // namespace chute::cli
