// One running copy of a job: an exclusive lock on DIR/run.lock, taken by
// the process that runs the job (a local worker's daemon or, on a Slurm
// node, chuted --run-job) for the run's whole life. A second copy (Slurm
// can start a job twice after a controller crash, or a node thought lost
// comes back) finds the lock held and exits without touching the
// directory. An open-file-description lock (fcntl F_OFD_SETLK): the kernel
// drops it when the process dies, SIGKILL included, and on NFS it is a
// POSIX lock that the server arbitrates between the nodes.
#pragma once

#include <filesystem>

namespace chute::server {

class JobDirLock {
 public:
  // Takes the lock without waiting. Throws JobDirBusy when another process
  // holds it, std::runtime_error when the file cannot be opened.
  explicit JobDirLock(const std::filesystem::path& job_dir);
  ~JobDirLock();
  JobDirLock(const JobDirLock&) = delete;
  JobDirLock& operator=(const JobDirLock&) = delete;

 private:
  int fd_ = -1;
};

struct JobDirBusy : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Whether some process holds the job's lock now (a test that takes
// nothing, so that it can never make a starting run refuse).
bool job_dir_locked(const std::filesystem::path& job_dir);

}  // namespace chute::server
