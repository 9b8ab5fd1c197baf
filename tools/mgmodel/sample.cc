#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <cstdio>

#include "core/engine/model.h"
#include "tools/mgmodel/commands.h"
#include "tools/mgmodel/material_output.h"

namespace mgmodel {

int Sample(const SampleArgs& args) {
  if (args.count < 1)
    return Fail(mg::InvalidArgumentError("--count must be >= 1"));
  auto model = mg::LoadModel(args.model);
  if (!model.ok()) return Fail(model.status());
  const auto& g = *model->generator;
  const auto& arch = g.architecture();
  const mg::FlashRenderer renderer =
      MakeFlashRenderer(arch.resolution, args.light_power);
  at::Generator rng = at::detail::createCPUGenerator(args.seed);
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> rows;
  for (int k = 0; k < args.count; ++k) {
    // The public "random" start: z ~ N(0, I) -> mapping -> truncation,
    // noise maps N(0, 1) (or zero with --zero-noise).
    const torch::Tensor z = torch::randn({1, arch.z_dim}, rng, torch::kFloat32);
    const torch::Tensor wplus = g.BroadcastAndTruncate(g.Mapping(z));
    std::vector<torch::Tensor> noise = g.ZeroNoise(1);
    if (!args.zero_noise) {
      for (auto& n : noise) n = torch::randn(n.sizes(), rng, torch::kFloat32);
    }
    char name[32];
    std::snprintf(name, sizeof(name), "/sample_%02d", k);
    auto row =
        WriteMaterial(g.Synthesis(wplus, noise), renderer, args.out + name);
    if (!row.ok()) return Fail(row.status());
    rows.push_back(*row);
  }
  const mg::Status s = WriteMosaic(rows, args.out + "/mosaic.png");
  if (!s.ok()) return Fail(s);
  std::printf("wrote %d samples (seed %llu) and %s/mosaic.png\n", args.count,
              static_cast<unsigned long long>(args.seed), args.out.c_str());
  return 0;
}

}  // namespace mgmodel
