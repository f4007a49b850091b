#include "server/job_dir_lock.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

#include "jobs/job_dir.h"

namespace chute::server {

namespace {

struct flock whole_file(short type) {
  struct flock l {};
  l.l_type = type;
  l.l_whence = SEEK_SET;
  l.l_start = 0;
  l.l_len = 0;
  return l;
}

}  // namespace

JobDirLock::JobDirLock(const std::filesystem::path& job_dir) {
  const auto path = job_dir / job::kRunLockFile;
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(path.string() + ": " + std::strerror(errno));
  auto l = whole_file(F_WRLCK);
  if (::fcntl(fd_, F_OFD_SETLK, &l) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    if (err == EAGAIN || err == EACCES)
      throw JobDirBusy("job directory " + job_dir.string() + " is being run by another process (it holds " +
                       path.string() + ")");
    throw std::runtime_error(path.string() + ": cannot lock: " + std::strerror(err));
  }
}

JobDirLock::~JobDirLock() {
  if (fd_ >= 0) ::close(fd_);  // closing drops the lock
}

bool job_dir_locked(const std::filesystem::path& job_dir) {
  const auto path = job_dir / job::kRunLockFile;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;  // never run
  auto l = whole_file(F_WRLCK);
  const bool held = ::fcntl(fd, F_OFD_GETLK, &l) == 0 && l.l_type != F_UNLCK;
  ::close(fd);
  return held;
}

}  // namespace chute::server
