#include <torch/torch.h>

#include <cstdio>
#include <fstream>

#include "core/engine/model.h"
#include "tools/mgmodel/commands.h"
#include "tools/mgmodel/material_output.h"

namespace mgmodel {
namespace {

// C x H x W float32, little-endian (the host order on supported targets).
mg::Status WriteRaw(const torch::Tensor& raw, const std::string& path) {
  const torch::Tensor t = raw[0].to(torch::kFloat32).contiguous();
  std::ofstream out(path, std::ios::binary);
  out.write(static_cast<const char*>(t.data_ptr()),
            static_cast<std::streamsize>(t.nbytes()));
  if (!out) return mg::InvalidArgumentError("cannot write " + path);
  return mg::OkStatus();
}

mg::StatusOr<std::vector<torch::Tensor>> NoiseOrZero(
    const std::string& path, const mg::stylegan2::Generator& g) {
  if (path.empty()) return g.ZeroNoise(1);
  return mg::LoadNoiseList(path, g.architecture());
}

}  // namespace

int Generate(const GenerateArgs& args) {
  auto model = mg::LoadModel(args.model);
  if (!model.ok()) return Fail(model.status());
  const auto& g = *model->generator;
  auto wplus = mg::LoadLatentFile(args.latent, g.architecture());
  if (!wplus.ok()) return Fail(wplus.status());
  auto noise = NoiseOrZero(args.noise, g);
  if (!noise.ok()) return Fail(noise.status());
  torch::NoGradGuard no_grad;
  const torch::Tensor raw = g.Synthesis(*wplus, *noise);  // [1,C,H,W]
  if (!args.raw.empty()) {
    const mg::Status s = WriteRaw(raw, args.raw);
    if (!s.ok()) return Fail(s);
  }
  if (raw.size(1) == 9 || args.raw.empty()) {
    const mg::Status s = WriteMaps(raw, args.out);
    if (!s.ok()) return Fail(s);
  }
  std::printf("wrote %s (%lldx%lld)%s%s\n", args.out.c_str(),
              static_cast<long long>(raw.size(-1)),
              static_cast<long long>(raw.size(-1)),
              args.raw.empty() ? "" : ", raw ", args.raw.c_str());
  return 0;
}

int Morph(const MorphArgs& args) {
  if (args.steps < 2)
    return Fail(mg::InvalidArgumentError("--steps must be >= 2"));
  auto model = mg::LoadModel(args.model);
  if (!model.ok()) return Fail(model.status());
  const auto& g = *model->generator;
  auto a = mg::LoadLatentFile(args.a, g.architecture());
  if (!a.ok()) return Fail(a.status());
  auto b = mg::LoadLatentFile(args.b, g.architecture());
  if (!b.ok()) return Fail(b.status());
  auto na = NoiseOrZero(args.noise_a, g);
  if (!na.ok()) return Fail(na.status());
  auto nb = NoiseOrZero(args.noise_b, g);
  if (!nb.ok()) return Fail(nb.status());
  const int64_t res = g.architecture().resolution;
  const mg::FlashRenderer renderer = MakeFlashRenderer(res, args.light_power);
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> rows;
  for (int k = 0; k < args.steps; ++k) {
    // Linear interpolation in W+ (and in the noise maps), paper Fig. 16.
    const double t = double(k) / (args.steps - 1);
    std::vector<torch::Tensor> noise;
    for (size_t i = 0; i < na->size(); ++i) {
      noise.push_back((*na)[i] * (1 - t) + (*nb)[i] * t);
    }
    const torch::Tensor raw = g.Synthesis(*a * (1 - t) + *b * t, noise);
    char name[32];
    std::snprintf(name, sizeof(name), "/step_%02d", k);
    auto row = WriteMaterial(raw, renderer, args.out + name);
    if (!row.ok()) return Fail(row.status());
    rows.push_back(*row);
  }
  const mg::Status s = WriteMosaic(rows, args.out + "/morph.png");
  if (!s.ok()) return Fail(s);
  std::printf("wrote %d steps and %s/morph.png\n", args.steps,
              args.out.c_str());
  return 0;
}

}  // namespace mgmodel
