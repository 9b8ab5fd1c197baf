#include "core/engine/stylegan2/random_weights.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <cmath>

#include "core/engine/stylegan2/state_dict_layout.h"

namespace mg::stylegan2 {
namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// outer([1,3,3,1], [1,3,3,1]) / 16 as [1,1,4,4].
torch::Tensor BlurKernel() {
  const torch::Tensor k = torch::tensor({1.0f, 3.0f, 3.0f, 1.0f});
  return (torch::outer(k, k) / 16.0).view({1, 1, 4, 4});
}

}  // namespace

Architecture RandomArchitecture(const RandomGeneratorConfig& c) {
  Architecture a;
  int blocks = 1;
  while ((4 << (blocks - 1)) < c.resolution) ++blocks;
  const int base = c.fmaps_base > 0 ? c.fmaps_base : 64 * c.max_channels;
  a.resolution = 4 << (blocks - 1);
  a.num_ws = 2 * blocks;
  a.w_dim = c.w_dim > 0 ? c.w_dim : c.max_channels;
  a.z_dim = c.z_dim > 0 ? c.z_dim : a.w_dim;
  a.mapping_width = c.mapping_width > 0 ? c.mapping_width : a.w_dim;
  a.image_channels = c.image_channels;
  a.mapping_layers = c.mapping_layers;
  for (int b = 0; b < blocks; ++b) {
    a.block_channels.push_back(std::min(base / (4 << b), c.max_channels));
  }
  a.noise_resolutions.push_back(4);
  for (int b = 1; b < blocks; ++b) {
    a.noise_resolutions.push_back(4 << b);
    a.noise_resolutions.push_back(4 << b);
  }
  return a;
}

StateDict RandomStateDict(const RandomGeneratorConfig& config) {
  torch::NoGradGuard no_grad;
  const Architecture arch = RandomArchitecture(config);
  at::Generator gen = at::detail::createCPUGenerator(config.seed);
  const double rgb_scale = 0.4 / std::sqrt(double(arch.block_channels.size()));
  auto randn = [&](const std::vector<int64_t>& shape, double scale) {
    return torch::randn(shape, gen, torch::kFloat32) * scale;
  };
  StateDict state;
  for (const KeySpec& spec : ExpectedLayout(arch)) {
    const std::string& k = spec.name;
    torch::Tensor t;
    if (EndsWith(k, ".kernel")) {
      t = BlurKernel();
    } else if (k.rfind("mapping.", 0) == 0) {
      // Raw equalised-lr values: TF draws N(0, std = 1 / lr_mul = 100).
      t = randn(spec.shape, EndsWith(k, ".bias") ? 10.0 : 100.0);
    } else if (k == "truncation.w_avg") {
      t = randn(spec.shape, 0.5);
    } else if (EndsWith(k, ".style.fc.weight")) {
      t = randn(spec.shape, 0.2);
    } else if (EndsWith(k, ".style.bias")) {
      t = randn(spec.shape, 0.1);
    } else if (EndsWith(k, ".noise_strength")) {
      t = randn(spec.shape, 0.2);
    } else if (k.rfind("synthesis.output", 0) == 0) {
      t = randn(spec.shape, EndsWith(k, ".bias") ? 0.05 : rgb_scale);
    } else if (EndsWith(k, ".bias")) {
      t = randn(spec.shape, 0.1);
    } else {  // conv weights, constant input, stored noise buffers
      t = randn(spec.shape, 1.0);
    }
    state[k] = t;
  }
  return state;
}

}  // namespace mg::stylegan2
