#include "core/engine/threads.h"

#include <torch/torch.h>

#include <thread>

#include "core/engine/host_allocator.h"

namespace mg {
void SetEngineThreads(int n) {
  KeepHostMemory();
  if (n <= 0) n = static_cast<int>(std::thread::hardware_concurrency());
  torch::set_num_threads(n > 0 ? n : 1);
}
}  // namespace mg
