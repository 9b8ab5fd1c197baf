#include "server/util/job_memory.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <limits>
#include <string>

#include "core/engine/device.h"
#include "core/engine/device_memory.h"

namespace mg::server {

namespace {

// Share of the usable memory one job may plan to hold at its peak; the
// rest is the server itself, fragmentation and virtual reservations.
constexpr double kSafeShare = 0.7;

constexpr int64_t kUnlimited = std::numeric_limits<int64_t>::max();

// The first number in `path`; kUnlimited when absent or "max".
int64_t ReadLimitFile(const std::string& path) {
  std::ifstream in(path);
  std::string word;
  if (!(in >> word) || word == "max") return kUnlimited;
  try {
    return std::stoll(word);
  } catch (const std::exception&) {
    return kUnlimited;
  }
}

// cgroup v2 memory.max, else v1 memory.limit_in_bytes, of this process's
// cgroup (as seen from inside a container, the root of the mount).
int64_t CgroupLimitBytes() {
  return std::min(ReadLimitFile("/sys/fs/cgroup/memory.max"),
                  ReadLimitFile("/sys/fs/cgroup/memory/memory.limit_in_bytes"));
}

// Address space still free under RLIMIT_AS.
int64_t AddressSpaceLeftBytes() {
  rlimit limit{};
  if (getrlimit(RLIMIT_AS, &limit) != 0 || limit.rlim_cur == RLIM_INFINITY) {
    return kUnlimited;
  }
  std::ifstream in("/proc/self/statm");
  int64_t pages = 0;
  in >> pages;  // total program size
  const int64_t used = pages * sysconf(_SC_PAGESIZE);
  return std::max<int64_t>(0, static_cast<int64_t>(limit.rlim_cur) - used);
}

int64_t PhysicalMemoryBytes() {
  return static_cast<int64_t>(sysconf(_SC_PHYS_PAGES)) * sysconf(_SC_PAGESIZE);
}

}  // namespace

int64_t DefaultJobMemoryBytes(int workers) {
  const int64_t usable = std::min(
      {CgroupLimitBytes(), AddressSpaceLeftBytes(), PhysicalMemoryBytes()});
  return static_cast<int64_t>(kSafeShare * static_cast<double>(usable) /
                              std::max(1, workers));
}

int64_t DefaultJobDeviceMemoryBytes(const std::string& device, int workers) {
  auto devices = DevicesFor(device);
  if (!devices.ok() || devices->empty() || !devices->front().is_cuda()) {
    return 0;
  }
  int64_t smallest = kUnlimited;
  for (const torch::Device& d : *devices) {
    smallest = std::min(smallest, DeviceMemoryOf(d).total_bytes);
  }
  if (smallest <= 0 || smallest == kUnlimited) return 0;
  const int64_t gpus = static_cast<int64_t>(devices->size());
  const int64_t sharing = (std::max(1, workers) + gpus - 1) / gpus;
  return static_cast<int64_t>(kSafeShare * static_cast<double>(smallest) /
                              static_cast<double>(sharing));
}

}  // namespace mg::server
