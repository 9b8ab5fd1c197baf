// How much memory a job may plan for: the default of --max-job-memory,
// which config parsing fills in (server/config.cc).
#pragma once

#include <cstdint>

namespace mg::server {

// The default --max-job-memory: a safe share of the least of the cgroup's
// memory limit, the address space left under RLIMIT_AS and physical RAM
// (LibTorch threads and glibc arenas reserve address space beyond what is
// resident; the share leaves room for that), split between `workers`, so
// that jobs running at once fit together.
int64_t DefaultJobMemoryBytes(int workers);

}  // namespace mg::server
