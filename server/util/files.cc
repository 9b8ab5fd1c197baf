#include "server/util/files.h"

#include <fcntl.h>
#include <unistd.h>

#include <filesystem>
#include <system_error>

namespace mg::server {

namespace fs = std::filesystem;

Status MakeDirs(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return InternalError("cannot create " + dir + ": " + ec.message());
  return OkStatus();
}

Status SyncPath(const std::string& path) {
  int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return InternalError("cannot open " + path + " to sync");
  int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) return InternalError("fsync failed on " + path);
  return OkStatus();
}

Status SyncTree(const std::string& root) {
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(root, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    MG_RETURN_IF_ERROR(SyncPath(it->path().string()));
  }
  if (ec) return InternalError("cannot list " + root + ": " + ec.message());
  return SyncPath(root);
}

Status DurableRename(const std::string& from, const std::string& to) {
  std::error_code ec;
  fs::rename(from, to, ec);
  if (ec) {
    return InternalError("cannot rename " + from + " to " + to + ": " +
                         ec.message());
  }
  return SyncPath(fs::path(to).parent_path().string());
}

int64_t TreeBytes(const std::string& path) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) {
    return static_cast<int64_t>(fs::file_size(path, ec));
  }
  int64_t total = 0;
  for (auto it = fs::recursive_directory_iterator(path, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    std::error_code e2;
    if (it->is_regular_file(e2)) {
      total += static_cast<int64_t>(it->file_size(e2));
    }
  }
  return total;
}

void RemoveTree(const std::string& path) {
  std::error_code ec;
  fs::remove_all(path, ec);
}

Status LinkOrCopyTree(const std::string& from, const std::string& to) {
  std::error_code ec;
  fs::create_directories(to, ec);
  if (ec) return InternalError("cannot create " + to + ": " + ec.message());
  for (auto it = fs::recursive_directory_iterator(from, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    fs::path rel = fs::relative(it->path(), from);
    fs::path dest = fs::path(to) / rel;
    if (it->is_directory()) {
      fs::create_directories(dest, ec);
    } else {
      fs::create_hard_link(it->path(), dest, ec);
      if (ec) {
        ec.clear();
        fs::copy_file(it->path(), dest, ec);
      }
    }
    if (ec) break;
  }
  if (ec) {
    return InternalError("cannot copy " + from + " to " + to + ": " +
                         ec.message());
  }
  return OkStatus();
}

bool IsPlainFileName(const std::string& name) {
  return !name.empty() && name != "." && name != ".." &&
         name.find('/') == std::string::npos &&
         name.find('\\') == std::string::npos &&
         name.find('\0') == std::string::npos && name.size() <= 255;
}

}  // namespace mg::server
