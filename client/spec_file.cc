#include "client/spec_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "jobs/job_spec_json.h"
#include "common/sha256.h"

namespace chute::cli {

namespace fs = std::filesystem;

namespace {

std::string size_text(std::size_t bytes) {
  if (bytes >= 1024 * 1024) return std::to_string(bytes / (1024 * 1024)) + " MiB";
  return std::to_string(bytes / 1024) + " kiB";
}

}  // namespace

std::string read_bounded(const std::string& path, std::size_t max_bytes) {
  const bool stdin_ = path == "-";
  const int fd = stdin_ ? STDIN_FILENO : ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error(std::string("cannot read: ") + std::strerror(errno));
  struct FdCloser {
    int fd;
    bool owned;
    ~FdCloser() {
      if (owned) ::close(fd);
    }
  } closer{fd, !stdin_};
  struct stat st {};
  if (::fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) throw std::runtime_error("cannot read: is a directory");
  std::string text;
  char buffer[64 * 1024];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("cannot read: ") + std::strerror(errno));
    }
    if (n == 0) break;
    if (text.size() + static_cast<std::size_t>(n) > max_bytes)
      throw std::runtime_error("more than " + size_text(max_bytes) + ": not a file chute reads whole here");
    text.append(buffer, static_cast<std::size_t>(n));
  }
  return text;
}

SpecFile read_spec_file(const std::string& path, bool read_initial_state) {
  SpecFile out;
  out.path = path;
  try {
    out.spec = job::parse_job_spec_json(read_bounded(path, kMaxSpecFileBytes));
  } catch (const std::exception& e) {
    throw std::runtime_error((path == "-" ? std::string("standard input") : path) + ": " + e.what());
  }
  auto& g = *out.spec.mutable_geometry();
  if (!g.has_initial_state_lammps_data()) return out;
  fs::path data = g.initial_state_lammps_data();
  if (data.is_relative() && path != "-") data = fs::path(path).parent_path() / data;
  data = fs::absolute(data).lexically_normal();
  g.set_initial_state_lammps_data(data.string());
  if (!read_initial_state) return out;
  InitialState state;
  state.name = data.filename().string();
  try {
    state.content = read_bounded(data.string(), kMaxInitialStateBytes);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": geometry.initial_state_lammps_data " + data.string() + ": " + e.what());
  }
  chute::Sha256 hash;
  hash.update(state.content);
  state.sha256_hex = hash.hex();
  out.initial_state = std::move(state);
  return out;
}

}  // namespace chute::cli
