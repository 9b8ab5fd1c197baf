// How much memory a job may plan for: the default of --max-job-memory,
// which config parsing fills in (server/config.cc), and of a GPU server's
// --max-job-device-memory (server/jobs/admission.cc).
#pragma once

#include <cstdint>
#include <string>

namespace mg::server {

// The default --max-job-memory: a safe share of the least of the cgroup's
// memory limit, the address space left under RLIMIT_AS and physical RAM
// (LibTorch threads and glibc arenas reserve address space beyond what is
// resident; the share leaves room for that), split between `workers`, so
// that jobs running at once fit together.
int64_t DefaultJobMemoryBytes(int workers);

// The default --max-job-device-memory of a server on `device` (cuda,
// cuda:N) with `workers`: the safe share of the smallest GPU's memory, split
// between the workers that share a GPU. 0 for the CPU, or when LibTorch
// cannot tell the GPU's memory.
int64_t DefaultJobDeviceMemoryBytes(const std::string& device, int workers);

}  // namespace mg::server
