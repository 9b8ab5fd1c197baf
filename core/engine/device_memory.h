// GPU memory as LibTorch's caching allocator counts it, for benchmarks,
// admission and /metrics. Compiled against the CUDA allocator only when
// LibTorch has CUDA (MG_WITH_CUDA, core/CMakeLists.txt); elsewhere, and for
// the CPU, every figure is -1 (unknown).
#pragma once

#include <torch/types.h>

#include <cstdint>

namespace mg {

struct DeviceMemory {
  int64_t allocated_bytes = -1;  // in tensors now
  int64_t peak_bytes = -1;       // in tensors at most since the last reset
  int64_t reserved_bytes = -1;   // held by the allocator
  int64_t total_bytes = -1;      // the device's memory
};

DeviceMemory DeviceMemoryOf(torch::Device device);
// Starts a new peak for DeviceMemoryOf(device).peak_bytes.
void ResetDevicePeak(torch::Device device);

}  // namespace mg
