#include "client/report_command.h"

#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "client/error_line.h"
#include "client/exit_status.h"

namespace chute::cli {

namespace fs = std::filesystem;

namespace {

// In a build tree the package is assembled next to the client
// (build/client/chute, build/python/chute); an installed chute finds the
// installed package on the interpreter's own path instead.
std::string build_tree_package_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return "";
  const fs::path dir = exe.parent_path().parent_path() / "python";
  return fs::exists(dir / "chute" / "report.py", ec) ? dir.string() : "";
}

}  // namespace

int report_command(const std::vector<std::string>& args) {
  // CHUTE_PYTHON picks another interpreter (one with matplotlib and h5py).
  const char* env_python = std::getenv("CHUTE_PYTHON");
  const std::string python = env_python && *env_python ? env_python : CHUTE_PYTHON;
  if (const std::string dir = build_tree_package_dir(); !dir.empty()) {
    const char* old = std::getenv("PYTHONPATH");
    const std::string path = old && *old ? dir + ":" + old : dir;
    setenv("PYTHONPATH", path.c_str(), 1);
  }
  std::vector<std::string> words = {python, "-m", "chute.report"};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  execvp(python.c_str(), argv.data());
  print_error("report: cannot run " + python + ": " + std::strerror(errno) +
              " (CHUTE_PYTHON names another interpreter)");
  return kExitFailure;
}

}  // namespace chute::cli
