#include "client/terminal_text.h"

#include <cstdio>

namespace chute::cli {

namespace {

// Length of the valid UTF-8 sequence starting at s[i] (2 to 4), or 0 if the
// bytes there are not one. Overlong forms, surrogates and code points above
// U+10FFFF are invalid; C1 controls (U+0080..U+009F) count as invalid too,
// since terminals act on them.
std::size_t utf8_length(std::string_view s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  std::size_t n = 0;
  char32_t cp = 0;
  if (c >= 0xC2 && c <= 0xDF) n = 2, cp = c & 0x1Fu;
  else if (c >= 0xE0 && c <= 0xEF) n = 3, cp = c & 0x0Fu;
  else if (c >= 0xF0 && c <= 0xF4) n = 4, cp = c & 0x07u;
  else return 0;
  if (i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    if ((b(i + k) & 0xC0u) != 0x80u) return 0;
    cp = (cp << 6) | (b(i + k) & 0x3Fu);
  }
  if ((n == 3 && cp < 0x800) || (n == 4 && cp < 0x10000) || cp > 0x10FFFF) return 0;
  if (cp >= 0xD800 && cp <= 0xDFFF) return 0;
  if (cp >= 0x80 && cp <= 0x9F) return 0;
  return n;
}

void append_escape(std::string& out, unsigned char c) {
  switch (c) {
    case '\n': out += "\\n"; return;
    case '\r': out += "\\r"; return;
    case '\t': out += "\\t"; return;
    default: {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    }
  }
}

}  // namespace

std::string printable(std::string_view text, std::size_t max_bytes) {
  const std::size_t keep = (max_bytes == 0 || text.size() <= max_bytes) ? text.size() : max_bytes;
  std::string out;
  out.reserve(keep + 16);
  std::size_t i = 0;
  while (i < keep) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7F) {
      out += static_cast<char>(c);
      ++i;
    } else if (const std::size_t n = c >= 0x80 ? utf8_length(text, i) : 0; n > 0 && i + n <= keep) {
      out.append(text.substr(i, n));
      i += n;
    } else if (n > 0) {
      break;  // a character cut by the limit is dropped whole
    } else {
      append_escape(out, c);
      ++i;
    }
  }
  if (i < text.size()) out += "...(" + std::to_string(text.size() - i) + " more bytes)";
  return out;
}

}  // namespace chute::cli
