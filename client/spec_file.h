// Reading what a user names on the command line as a spec: a file, "-"
// (standard input) or, refused clearly, a directory; every read bounded, so
// that /dev/zero or a mistyped multi-GB file is one error line rather than
// memory exhaustion. Shared by `chute run`, `submit` and `sweep`.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "chute/v1/job_spec.pb.h"

namespace chute::cli {

// A spec is a few kB; chuted refuses one over 64 kB (--max-spec-bytes).
inline constexpr std::size_t kMaxSpecFileBytes = 1024 * 1024;
// The LAMMPS data file a spec starts from, uploaded with the job (the
// 36k-sphere benchmark state is 8 MB).
inline constexpr std::size_t kMaxInitialStateBytes = 64 * 1024 * 1024;

// The whole of `path` ("-": standard input), at most `max_bytes`. Throws
// std::runtime_error, without the path (the caller names it): a directory,
// an unreadable file, more than max_bytes.
std::string read_bounded(const std::string& path, std::size_t max_bytes);

// An initial state read for upload: its base name, content and SHA-256.
struct InitialState {
  std::string name;
  std::string content;
  std::string sha256_hex;
};

struct SpecFile {
  std::string path;   // as given ("-" for standard input)
  chute::v1::JobSpec spec;  // as written, geometry.initial_state_lammps_data made absolute
  std::optional<InitialState> initial_state;
};

// Reads and parses the spec at `path`; a geometry.initial_state_lammps_data
// relative to the spec file's directory (to the working directory for "-")
// is made absolute, and with `read_initial_state` the file is read (at most
// kMaxInitialStateBytes) for upload. Throws std::runtime_error whose
// message starts with the path.
SpecFile read_spec_file(const std::string& path, bool read_initial_state);

}  // namespace chute::cli
