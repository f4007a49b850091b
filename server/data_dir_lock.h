// One chuted per data directory: an exclusive flock on DATA_DIR/chuted.lock,
// held for the daemon's life. A second daemon on the same directory would
// requeue the first one's running jobs and run them again at the same time;
// with the lock it refuses to start instead. The kernel drops the lock when
// the process dies, SIGKILL included, so a crash never leaves it stale.
#pragma once

#include <filesystem>

namespace chute::server {

class DataDirLock {
 public:
  // Takes the lock without waiting. Throws std::runtime_error naming the
  // directory when another process holds it, or when the file cannot be
  // opened.
  explicit DataDirLock(const std::filesystem::path& data_dir);
  ~DataDirLock();
  DataDirLock(const DataDirLock&) = delete;
  DataDirLock& operator=(const DataDirLock&) = delete;

 private:
  int fd_ = -1;
};

inline constexpr const char* kLockFileName = "chuted.lock";

}  // namespace chute::server
