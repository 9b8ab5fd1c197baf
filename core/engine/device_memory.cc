#include "core/engine/device_memory.h"

#ifdef MG_WITH_CUDA
#include <c10/cuda/CUDACachingAllocator.h>
#include <cuda_runtime_api.h>
#endif

namespace mg {

#ifdef MG_WITH_CUDA
namespace {
constexpr size_t kAggregate = 0;  // StatType::AGGREGATE: all pools
}  // namespace

DeviceMemory DeviceMemoryOf(torch::Device device) {
  DeviceMemory m;
  if (!device.is_cuda()) return m;
  const auto index = device.has_index() ? device.index() : 0;
  const auto stats = c10::cuda::CUDACachingAllocator::getDeviceStats(index);
  m.allocated_bytes = stats.allocated_bytes[kAggregate].current;
  m.peak_bytes = stats.allocated_bytes[kAggregate].peak;
  m.reserved_bytes = stats.reserved_bytes[kAggregate].current;
  cudaDeviceProp prop{};
  if (cudaGetDeviceProperties(&prop, index) == cudaSuccess)
    m.total_bytes = static_cast<int64_t>(prop.totalGlobalMem);
  return m;
}

void ResetDevicePeak(torch::Device device) {
  if (device.is_cuda())
    c10::cuda::CUDACachingAllocator::resetPeakStats(
        device.has_index() ? device.index() : 0);
}
#else
DeviceMemory DeviceMemoryOf(torch::Device) { return {}; }
void ResetDevicePeak(torch::Device) {}
#endif

}  // namespace mg
