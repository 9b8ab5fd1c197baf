#include "core/engine/optim/starts.h"

#include <torch/torch.h>

#include <filesystem>

#include "core/engine/device.h"
#include "core/engine/svbrdf_maps.h"

namespace mg {

namespace {

constexpr int kEmbedIterations = 200;
constexpr double kHighlightRatio = 2.0;

// Constant glossy material in the encoded space: dark diffuse, specular 0.5,
// roughness at the latent clamp's low end, flat normals.
torch::Tensor GlossyTarget(int64_t res, int64_t channels,
                           torch::TensorOptions opts) {
  auto t = torch::zeros({1, channels, res, res}, opts);
  t.narrow(1, channels::kDiffuse, 3).fill_(0.1 * 2 - 1);
  t.narrow(1, channels::kRoughness, 1).fill_(-0.5);
  t.narrow(1, channels::kSpecular, 3).fill_(0.5 * 2 - 1);
  return t;
}

LatentStart Embed(const Model& model) {
  const auto& g = *model.generator;
  LatentStart s = MeanStart(model);
  s.name = "specular";
  auto w = s.wplus.clone().set_requires_grad(true);
  std::vector<torch::Tensor> noise;
  for (auto& n : s.noise) noise.push_back(n.clone().set_requires_grad(true));
  std::vector<torch::Tensor> params = noise;
  params.push_back(w);
  const auto& arch = g.architecture();
  auto target = GlossyTarget(arch.resolution, arch.image_channels, w.options());
  torch::optim::Adam adam(params, torch::optim::AdamOptions(0.02));
  for (int i = 0; i < kEmbedIterations; ++i) {
    adam.zero_grad();
    auto maps =
        ClampEncodedMaps(g.Synthesis(w, noise), RoughnessClamp::kLatent);
    auto loss = (maps - target).pow(2).mean();
    loss.backward();
    adam.step();
  }
  s.wplus = w.detach();
  s.noise.clear();
  for (auto& n : noise) s.noise.push_back(n.detach());
  return s;
}

}  // namespace

LatentStart MeanStart(const Model& model) {
  LatentStart s;
  s.name = "mean";
  s.wplus = model.MeanLatent().detach().clone();
  s.noise = model.generator->ZeroNoise(1);
  return s;
}

LatentStart RandomStart(const Model& model) {
  torch::NoGradGuard no_grad;
  const auto& g = *model.generator;
  LatentStart s;
  s.name = "random";
  auto z = HostRandn({1, g.architecture().z_dim}, g.options());
  s.wplus = g.BroadcastAndTruncate(g.Mapping(z));
  for (auto& n : g.ZeroNoise(1))
    s.noise.push_back(HostRandn(n.sizes(), n.options()));
  return s;
}

StatusOr<LatentStart> SpecularStart(const Model& model,
                                    const std::string& cache_dir) {
  if (model.has_specular_start()) {
    LatentStart s;
    s.name = "specular";
    s.wplus = model.latent_const_w.detach().clone();
    for (const auto& n : model.latent_const_noise)
      s.noise.push_back(
          n.detach().clone().view({1, 1, n.size(-2), n.size(-1)}));
    return s;
  }
  namespace fs = std::filesystem;
  const std::string key =
      model.generator_sha256.empty() ? "unkeyed" : model.generator_sha256;
  const fs::path path =
      cache_dir.empty()
          ? fs::path()
          : fs::path(cache_dir) / ("specular_start_" + key + ".pt");
  if (!path.empty() && fs::exists(path)) {
    std::vector<torch::Tensor> saved;
    try {
      torch::load(saved, path.string());
      const size_t layers = model.generator->ZeroNoise(1).size();
      if (saved.size() == layers + 1) {
        const auto device = model.generator->options().device();
        LatentStart s;
        s.name = "specular";
        s.wplus = saved[0].to(device);
        for (size_t i = 1; i < saved.size(); ++i)
          s.noise.push_back(saved[i].to(device));
        return s;
      }
    } catch (const c10::Error&) {
      // A torn or foreign cache file: derive again and overwrite it.
    }
  }
  LatentStart s = Embed(model);
  if (!path.empty()) {
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
    // On the host, so any device reads it.
    std::vector<torch::Tensor> saved = {s.wplus.cpu()};
    for (const auto& n : s.noise) saved.push_back(n.cpu());
    try {
      const std::string tmp = path.string() + ".tmp";
      torch::save(saved, tmp);
      fs::rename(tmp, path, ec);
    } catch (const c10::Error&) {
      // The cache is an optimisation; a read-only data dir is not an error.
    }
  }
  return s;
}

bool ShowsHighlights(const torch::Tensor& photos) {
  torch::NoGradGuard no_grad;
  const auto opts = photos.options().dtype(torch::kFloat32);
  auto lum =
      (photos.to(opts) *
       torch::tensor({0.2126f, 0.7152f, 0.0722f}, opts).view({1, 3, 1, 1}))
          .sum(1)
          .flatten(1);  // [N,HW]
  int with = 0;
  for (int64_t i = 0; i < lum.size(0); ++i) {
    auto sorted = std::get<0>(lum[i].sort());
    const int64_t n = sorted.numel();
    const double median = sorted[n / 2].item<double>();
    const double peak = sorted[std::min(n - 1, n * 999 / 1000)].item<double>();
    if (peak > kHighlightRatio * std::max(median, 1e-3)) ++with;
  }
  return 2 * with >= lum.size(0);
}

}  // namespace mg
