// One mgserver per data directory: an exclusive flock on DATA/mgserver.lock,
// taken before recovery touches any job and held until the process exits
// (the kernel drops it on any exit, SIGKILL included, so a restart never
// waits for a stale lock).
#pragma once

#include <string>

#include "core/engine/status.h"

namespace mg::server {

class DataDirLock {
 public:
  // FAILED_PRECONDITION naming the holder's pid when another process holds
  // the lock; nothing in the folder changes then.
  static StatusOr<DataDirLock> Acquire(const std::string& data_dir);
  DataDirLock(DataDirLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
  DataDirLock& operator=(DataDirLock&&) = delete;
  ~DataDirLock();

 private:
  explicit DataDirLock(int fd) : fd_(fd) {}
  int fd_;
};

}  // namespace mg::server
