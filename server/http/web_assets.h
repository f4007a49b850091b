// The web view's own files (assets/: the page, its script and style),
// built into chuted by embed_assets.cmake so that it serves them from
// memory wherever it is installed.
#pragma once

#include <string_view>

namespace chute::server::http {

struct Asset {
  std::string_view body;
  const char* content_type;
};

// "/index.html", "/app.js", ...; null for any other name.
const Asset* find_asset(std::string_view name);

}  // namespace chute::server::http
