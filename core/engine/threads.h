// LibTorch starts with one intra-op thread here; every tool sets it. It
// also keeps freed host memory in the process (host_allocator.h).
#pragma once

namespace mg {
// n <= 0 means all hardware threads.
void SetEngineThreads(int n);
}  // namespace mg
