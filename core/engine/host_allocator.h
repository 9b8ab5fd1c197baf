// Keeps freed host memory in the process instead of returning it to the
// kernel. LibTorch's CPU tensors come straight from malloc; glibc serves
// every block over 32 MB (a VGG activation at 256^2 is ~120 MB) with a fresh
// mmap and unmaps it on free, so each iteration page-faults and zeroes
// gigabytes again: measured here, a full-size latent step took 10.9 s this
// way and 3.2 s with the heap kept (docs/benchmarks.md).
#pragma once

namespace mg {
// Idempotent; a no-op outside glibc. The price is that the process keeps its
// peak heap until it exits.
void KeepHostMemory();
}  // namespace mg
