// The engine's compute device: the --device names the tools take, refusing
// a device this LibTorch build cannot reach at start-up, the numerics a GPU
// run pins, and the counted device-to-host reads of the fit loop.
#pragma once

#include <torch/types.h>

#include <cstdint>
#include <string>
#include <vector>

#include "core/engine/status.h"

namespace mg {

// "cpu", "cuda" (the current GPU) or "cuda:N". Errors name the device and
// the reason: CUDA asked of a LibTorch without CUDA (or without a visible
// GPU), or an index past the visible GPUs.
StatusOr<torch::Device> ParseDevice(const std::string& name);

// The devices `name` spreads work over: every visible GPU for "cuda", the
// one named otherwise.
StatusOr<std::vector<torch::Device>> DevicesFor(const std::string& name);

// TF32 off in cuBLAS and cuDNN (LibTorch enables it for cuDNN convolutions):
// it rounds the generator's and VGG's inputs to 10 mantissa bits. Kept off
// until measured against the float64 renderer (docs/benchmarks.md, "GPU").
void PinDeviceNumerics();

// Normal draws from the CPU generator, moved to `options`' device: a seed
// gives the same starts on every device.
torch::Tensor HostRandn(at::IntArrayRef sizes, torch::TensorOptions options);

// A float64 CPU copy of `t`: on a GPU each one waits for the work queued
// before it, so the fit loop reads through here and the reads are counted.
torch::Tensor ReadToHost(const torch::Tensor& t);
// ReadToHost calls so far, over all threads.
int64_t HostReadCount();

}  // namespace mg
