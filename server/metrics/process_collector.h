// The standard process_* metrics of a Prometheus client (CPU time, memory,
// file descriptors, start time), read from /proc/self at each scrape, and
// mg_memory_limit_bytes, the cgroup's memory limit they are measured against,
// and mg_gpu_memory_bytes per visible GPU (with a CUDA LibTorch).
#pragma once

#include <prometheus/collectable.h>
#include <prometheus/metric_family.h>

#include <vector>

namespace mg::server {

class ProcessCollector : public prometheus::Collectable {
 public:
  std::vector<prometheus::MetricFamily> Collect() const override;
};

}  // namespace mg::server
