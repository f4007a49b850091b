// The user's chute configuration file, $XDG_CONFIG_HOME/chute/config (or
// ~/.config/chute/config): `key = value` lines, `#` comment lines, keys
// `server`, `token` and `tls_ca`. It may hold a token, so a file that group
// or others may read or write is refused.
#pragma once

#include <optional>
#include <string>

namespace chute::cli {

struct ClientConfig {
  std::string path;  // where it was read from ("" when there is none)
  std::optional<std::string> server;
  std::optional<std::string> token;
  std::optional<std::string> tls_ca;  // a relative path is taken from the file's directory
};

// Where the file is looked for.
std::string client_config_path();

// The file at client_config_path(), or an empty ClientConfig when it does
// not exist. Throws UsageError naming the file (and the line): unreadable,
// mode open to group/others, an unknown key, a line without '='.
ClientConfig read_client_config();

}  // namespace chute::cli
