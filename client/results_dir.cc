#include "client/results_dir.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include "server/job/extend_spec.h"

namespace chute::cli {

namespace fs = std::filesystem;

namespace {

constexpr const char* kChuteFiles[] = {kSpecFileName,       kResultsFileName,   kCheckpointFileName,
                                       kTrajectoryFileName, kFinalDataFileName, job::kFinalStateFileName};

bool written_by_chute(const fs::path& name) {
  const std::string n = name.string();
  for (const char* f : kChuteFiles)
    if (n == f || n == std::string(f) + ".tmp") return true;
  return false;
}

}  // namespace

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
  for (const char* name : kChuteFiles) {
    fs::remove(dir / name);
    fs::remove(dir / (std::string(name) + ".tmp"));
  }
}

void write_file_atomically(const fs::path& path, std::string_view text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.close();
    if (!out) {
      const int err = errno;
      std::error_code ignored;
      fs::remove(tmp, ignored);
      throw std::runtime_error("cannot write " + tmp.string() + ": " + std::strerror(err));
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw std::runtime_error("cannot rename " + tmp.string() + " to " + path.string() + ": " +
                             std::strerror(err));
  }
}

}  // namespace chute::cli
