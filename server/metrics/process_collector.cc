#include "server/metrics/process_collector.h"

#include <dirent.h>
#include <sys/resource.h>
#include <torch/cuda.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>

#include "core/engine/device_memory.h"

namespace mg::server {

namespace {

struct ProcessStat {
  double cpu_seconds = 0;
  double virtual_bytes = 0;
  double resident_bytes = 0;
  double start_time_seconds = 0;  // since the Unix epoch
};

// /proc/self/stat fields after the command name (which may hold spaces and
// parentheses, hence the last ')'): utime 14, stime 15, starttime 22,
// vsize 23, rss 24 (pages), numbered from 1 as in proc(5).
bool ReadStat(ProcessStat* out) {
  std::ifstream in("/proc/self/stat");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  const size_t close = text.rfind(')');
  if (close == std::string::npos) return false;
  std::istringstream fields(text.substr(close + 2));
  std::vector<std::string> f;
  for (std::string s; fields >> s;) f.push_back(s);
  // f[0] is field 3 (state).
  auto field = [&f](int n) { return std::stod(f.at(n - 3)); };
  const double ticks = static_cast<double>(sysconf(_SC_CLK_TCK));
  const double page = static_cast<double>(sysconf(_SC_PAGESIZE));
  try {
    out->cpu_seconds = (field(14) + field(15)) / ticks;
    out->virtual_bytes = field(23);
    out->resident_bytes = field(24) * page;
    double boot_time = 0;
    std::ifstream proc_stat("/proc/stat");
    for (std::string key; proc_stat >> key;) {
      if (key == "btime") {
        proc_stat >> boot_time;
        break;
      }
    }
    out->start_time_seconds = boot_time + field(22) / ticks;
  } catch (const std::exception&) {
    return false;
  }
  return true;
}

double OpenFds() {
  DIR* dir = opendir("/proc/self/fd");
  if (!dir) return 0;
  double n = 0;
  while (const dirent* e = readdir(dir)) {
    if (e->d_name[0] != '.') ++n;
  }
  closedir(dir);
  return n - 1;  // the descriptor of this very listing
}

// The memory limit of this process's cgroup (v2, then v1); 0 when none is
// set. The "memory near limit" alert divides the resident size by it.
double CgroupMemoryLimit() {
  for (const char* file : {"/sys/fs/cgroup/memory.max",
                           "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
    std::ifstream in(file);
    std::string text;
    if (!(in >> text)) continue;
    if (text == "max") return 0;
    try {
      const double limit = std::stod(text);
      // cgroup v1 reports "no limit" as a huge page-aligned number.
      return limit >= 1e18 ? 0 : limit;
    } catch (const std::exception&) {
      return 0;
    }
  }
  return 0;
}

prometheus::MetricFamily One(const char* name, const char* help,
                             prometheus::MetricType type, double value) {
  prometheus::ClientMetric metric;
  if (type == prometheus::MetricType::Counter) {
    metric.counter.value = value;
  } else {
    metric.gauge.value = value;
  }
  return {name, help, type, {metric}};
}

// mg_gpu_memory_bytes{device, kind} from LibTorch's caching allocator, per
// visible GPU; none without CUDA (device_memory.h).
void AddGpuMemory(std::vector<prometheus::MetricFamily>& out) {
  prometheus::MetricFamily family{
      "mg_gpu_memory_bytes",
      "GPU memory per device: allocated (in tensors), reserved (held by "
      "LibTorch's caching allocator) and total.",
      prometheus::MetricType::Gauge,
      {}};
  const auto count = static_cast<int64_t>(torch::cuda::device_count());
  for (int64_t i = 0; i < count; ++i) {
    const torch::Device device(torch::kCUDA, static_cast<c10::DeviceIndex>(i));
    const DeviceMemory m = DeviceMemoryOf(device);
    for (const auto& [kind, bytes] : {std::pair{"allocated", m.allocated_bytes},
                                      std::pair{"reserved", m.reserved_bytes},
                                      std::pair{"total", m.total_bytes}}) {
      if (bytes < 0) continue;
      prometheus::ClientMetric metric;
      metric.label = {{"device", device.str()}, {"kind", kind}};
      metric.gauge.value = static_cast<double>(bytes);
      family.metric.push_back(metric);
    }
  }
  if (!family.metric.empty()) out.push_back(std::move(family));
}

}  // namespace

std::vector<prometheus::MetricFamily> ProcessCollector::Collect() const {
  using prometheus::MetricType;
  std::vector<prometheus::MetricFamily> out;
  ProcessStat stat;
  if (ReadStat(&stat)) {
    out.push_back(One("process_cpu_seconds_total",
                      "Total user and system CPU time spent in seconds.",
                      MetricType::Counter, stat.cpu_seconds));
    out.push_back(One("process_resident_memory_bytes",
                      "Resident memory size in bytes.", MetricType::Gauge,
                      stat.resident_bytes));
    out.push_back(One("process_virtual_memory_bytes",
                      "Virtual memory size in bytes.", MetricType::Gauge,
                      stat.virtual_bytes));
    out.push_back(One("process_start_time_seconds",
                      "Start time of the process since unix epoch in seconds.",
                      MetricType::Gauge, stat.start_time_seconds));
  }
  out.push_back(One("process_open_fds", "Number of open file descriptors.",
                    MetricType::Gauge, OpenFds()));
  rlimit limit{};
  if (getrlimit(RLIMIT_NOFILE, &limit) == 0) {
    out.push_back(One("process_max_fds",
                      "Maximum number of open file descriptors.",
                      MetricType::Gauge, static_cast<double>(limit.rlim_cur)));
  }
  out.push_back(One("mg_memory_limit_bytes",
                    "Memory limit of the server's cgroup; 0 when unlimited.",
                    MetricType::Gauge, CgroupMemoryLimit()));
  AddGpuMemory(out);
  return out;
}

}  // namespace mg::server
