#include "server/app/data_dir_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace mg::server {

namespace {
constexpr char kLockFile[] = "/mgserver.lock";
}  // namespace

StatusOr<DataDirLock> DataDirLock::Acquire(const std::string& data_dir) {
  const std::string path = data_dir + kLockFile;
  const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    return FailedPreconditionError("cannot open " + path + ": " +
                                   std::strerror(errno));
  }
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char pid[32] = {};
    const ssize_t n = pread(fd, pid, sizeof(pid) - 1, 0);
    close(fd);
    if (err == EWOULDBLOCK) {
      return FailedPreconditionError(
          "data directory " + data_dir + " is in use by another mgserver" +
          (n > 0 ? " (pid " + std::string(pid, strcspn(pid, "\n")) + ")"
                 : std::string()) +
          "; stop it or give this one another --data");
    }
    return FailedPreconditionError("cannot lock " + path + ": " +
                                   std::strerror(err));
  }
  // The holder's pid, for the message a second server prints.
  const std::string pid = std::to_string(getpid()) + "\n";
  if (ftruncate(fd, 0) != 0 || pwrite(fd, pid.data(), pid.size(), 0) !=
                                   static_cast<ssize_t>(pid.size())) {
    // The lock is what matters; the pid is only for messages.
  }
  return DataDirLock(fd);
}

DataDirLock::~DataDirLock() {
  if (fd_ >= 0) close(fd_);  // releases the flock
}

}  // namespace mg::server
