// Small helpers of the tests that drive the real binaries: reading what
// they wrote, writing a spec for them, running `chute` against a daemon.
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "jobs/job_spec_json.h"
#include "tests/subprocess.h"

namespace chute::test_support {

inline bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// The whole file, bytes as they are ("" if it cannot be read).
inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// `spec` as JSON at `path`; returns `path`.
inline std::filesystem::path write_spec(const std::filesystem::path& path, const v1::JobSpec& spec) {
  std::ofstream(path) << job::job_spec_to_json(spec);
  return path;
}

#ifdef CHUTE_BIN
// `chute ARGS... --server SERVER`, the binary this test was built with.
inline ProcessResult chute(const std::string& server, std::vector<std::string> args, double timeout = 240) {
  args.insert(args.begin(), CHUTE_BIN);
  args.push_back("--server");
  args.push_back(server);
  return run_process(args, timeout);
}
#endif

}  // namespace chute::test_support
