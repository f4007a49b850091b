// Text that came from the daemon (job names, failure reasons, owners, log
// lines) is someone else's input: printed raw, an ESC sequence or a newline
// in it could clear or rewrite the reader's screen. Every such string goes
// through printable() before it reaches a terminal.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace chute::cli {

// Longest text one field echoes by default; the rest is cut with a note.
inline constexpr std::size_t kMaxEchoBytes = 200;
// Longest message of the daemon's an error line echoes.
inline constexpr std::size_t kMaxErrorEcho = 1000;

// `text` with every control character (C0, DEL, C1) and every byte of
// invalid UTF-8 written as a visible escape (\n, \t, \x1b, ...), cut after
// `max_bytes` of the original with "...(N more bytes)". Valid non-ASCII
// UTF-8 is kept as it is. max_bytes = 0: no cut.
std::string printable(std::string_view text, std::size_t max_bytes = kMaxEchoBytes);

}  // namespace chute::cli
