#include "core/engine/device.h"

#include <ATen/Context.h>
#include <torch/cuda.h>
#include <torch/torch.h>

#include <atomic>

namespace mg {

namespace {

std::atomic<int64_t> host_reads{0};

std::string Visible(int64_t count) {
  return std::to_string(count) + " CUDA device(s) visible";
}

}  // namespace

StatusOr<torch::Device> ParseDevice(const std::string& name) {
  const std::string expected = ": expected cpu, cuda or cuda:N";
  torch::Device device(torch::kCPU);
  try {
    device = torch::Device(name);
  } catch (const c10::Error&) {
    return InvalidArgumentError("--device " + name + expected);
  }
  if (device.is_cpu()) {
    if (device.has_index() && device.index() != 0)
      return InvalidArgumentError("--device " + name + expected);
    return torch::Device(torch::kCPU);
  }
  if (!device.is_cuda())
    return InvalidArgumentError("--device " + name + expected);
  if (!torch::cuda::is_available()) {
    return FailedPreconditionError(
        "--device " + name +
        ": CUDA is not available (this LibTorch build has no CUDA support or "
        "sees no GPU); build against a CUDA LibTorch or use --device cpu");
  }
  const auto count = static_cast<int64_t>(torch::cuda::device_count());
  if (device.has_index() && device.index() >= count)
    return FailedPreconditionError("--device " + name + ": " + Visible(count));
  return device;
}

StatusOr<std::vector<torch::Device>> DevicesFor(const std::string& name) {
  MG_ASSIGN_OR_RETURN(torch::Device device, ParseDevice(name));
  if (!device.is_cuda() || device.has_index()) return std::vector{device};
  std::vector<torch::Device> all;
  const auto count = static_cast<int64_t>(torch::cuda::device_count());
  for (int64_t i = 0; i < count; ++i)
    all.emplace_back(torch::kCUDA, static_cast<c10::DeviceIndex>(i));
  return all;
}

void PinDeviceNumerics() {
  at::globalContext().setAllowTF32CuBLAS(false);
  at::globalContext().setAllowTF32CuDNN(false);
}

torch::Tensor HostRandn(at::IntArrayRef sizes, torch::TensorOptions options) {
  return torch::randn(sizes, options.device(torch::kCPU)).to(options.device());
}

torch::Tensor ReadToHost(const torch::Tensor& t) {
  ++host_reads;
  return t.detach().to(torch::kCPU, torch::kFloat64).contiguous();
}

int64_t HostReadCount() { return host_reads.load(); }

}  // namespace mg
