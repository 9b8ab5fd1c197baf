// LibTorch starts with one intra-op thread here; every tool sets it.
#pragma once

namespace mg {
// n <= 0 means all hardware threads.
void SetEngineThreads(int n);
}  // namespace mg
