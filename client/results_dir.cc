#include "client/results_dir.h"

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include "common/sha256.h"
#include "jobs/job_dir.h"

namespace chute::cli {

namespace fs = std::filesystem;

namespace {

bool written_by_chute(const fs::path& name) {
  const std::string n = name.string();
  for (const char* f : job::kRunCommandFiles)
    if (n == f || n == std::string(f) + ".tmp") return true;
  return false;
}

// The length of the valid UTF-8 sequence at s[i] for a code point that is
// printable (U+00A0 and above); 0 for an invalid or control one.
std::size_t utf8_char(std::string_view s, std::size_t i) {
  const auto b = static_cast<unsigned char>(s[i]);
  std::size_t n = 0;
  char32_t cp = 0;
  if (b >= 0xC2 && b <= 0xDF) n = 2, cp = b & 0x1F;
  else if (b >= 0xE0 && b <= 0xEF) n = 3, cp = b & 0x0F;
  else if (b >= 0xF0 && b <= 0xF4) n = 4, cp = b & 0x07;
  else return 0;
  if (i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    const auto c = static_cast<unsigned char>(s[i + k]);
    if ((c & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (c & 0x3F);
  }
  // Overlong forms, surrogates, beyond U+10FFFF, C1 controls.
  if ((n == 3 && cp < 0x800) || (n == 4 && (cp < 0x10000 || cp > 0x10FFFF)) || (cp >= 0xD800 && cp <= 0xDFFF) ||
      cp < 0xA0)
    return 0;
  return n;
}

}  // namespace

std::string results_dir_name(std::string_view name, std::string_view suffix) {
  if (name.empty()) name = "job";
  std::string out;
  bool cut = false;
  for (std::size_t i = 0; i < name.size();) {
    const auto c = static_cast<unsigned char>(name[i]);
    std::size_t n = 1;
    std::string piece;
    if (c < 0x80) piece = (std::isalnum(c) || std::strchr("._=+-", c)) && c != 0 ? std::string(1, char(c)) : "_";
    else if ((n = utf8_char(name, i)) > 0) piece = std::string(name.substr(i, n));
    else n = 1, piece = "_";
    if (out.size() + piece.size() > kMaxDirNameBytes) {
      cut = true;
      break;
    }
    out += piece;
    i += n;
  }
  if (out[0] == '.') out[0] = '_';
  if (cut) {
    chute::Sha256 hash;
    hash.update(name);
    out += '~';
    out.append(hash.hex(), 0, 8);
  }
  // The suffix (a job id, from the daemon) is held to the same characters.
  for (std::size_t i = 0; i < suffix.size() && i < kMaxDirNameBytes; ++i) {
    const auto c = static_cast<unsigned char>(suffix[i]);
    out += c != 0 && (std::isalnum(c) || std::strchr("._=+-", c)) ? static_cast<char>(c) : '_';
  }
  return out;
}

void prepare_results_dir(const fs::path& dir, bool force) {
  if (!fs::exists(dir)) {
    fs::create_directories(dir);
    return;
  }
  if (!fs::is_directory(dir))
    throw ResultsDirError("--out " + dir.string() + " exists and is not a directory");
  if (fs::is_empty(dir)) return;
  if (!force)
    throw ResultsDirError("--out " + dir.string() +
                          " exists and is not empty (--force replaces an earlier run's results)");
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file() || !written_by_chute(entry.path().filename()))
      throw ResultsDirError("--out " + dir.string() + " holds " +
                            entry.path().filename().string() +
                            ", which chute did not write; --force only replaces a results directory");
  }
  for (const char* name : job::kRunCommandFiles) {
    fs::remove(dir / name);
    fs::remove(dir / (std::string(name) + ".tmp"));
  }
}


}  // namespace chute::cli
