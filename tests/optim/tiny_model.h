// A random-weight 32^2 MaterialGAN for optimiser tests, and the maps of a
// latent through it (as the optimiser clamps them).
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "core/engine/model.h"
#include "core/engine/optim/latent_problem.h"
#include "core/engine/stylegan2/random_weights.h"
#include "core/engine/svbrdf_maps.h"

namespace mg::testing {

// `roughness`/`specular` (encoded, added to the last output layer's bias)
// push every output glossy or matte, so a scene shows highlights or not.
inline Model TinyModel(uint64_t seed, double roughness = 0,
                       double specular = 0) {
  stylegan2::RandomGeneratorConfig cfg;
  cfg.resolution = 32;
  cfg.max_channels = 32;
  cfg.mapping_layers = 2;
  cfg.seed = seed;
  auto state = stylegan2::RandomStateDict(cfg);
  auto& bias = state.at("synthesis.output3.bias");
  bias = bias.clone();
  bias[channels::kRoughness] += roughness;
  bias.narrow(0, channels::kSpecular, 3).add_(specular);
  Model m;
  m.generator = stylegan2::Generator::FromStateDict(state).value();
  m.generator_sha256 = "tiny" + std::to_string(seed);
  return m;
}

// Ground truth clamped as the latent path's maps are: every channel to
// [-1, 1], roughness (channel 5, after diffuse 0-2 and normal 3-4) to
// [-0.5, 0.5]. Written out here, not with the product's ClampEncodedMaps,
// so that a wrong clamp there cannot agree with itself.
inline torch::Tensor ClampedLikeTheLatentPath(const torch::Tensor& maps) {
  torch::Tensor out = maps.clamp(-1, 1);
  out.select(1, 5).clamp_(-0.5, 0.5);
  return out;
}

// Maps [1,9,R,R] of `start` through the model's generator.
inline torch::Tensor MapsOf(const Model& model, const LatentStart& start) {
  torch::NoGradGuard no_grad;
  return ClampedLikeTheLatentPath(
      model.generator->Synthesis(start.wplus, start.noise));
}

// A latent well away from the mean: the mean plus a random mapped z.
inline LatentStart FarLatent(const Model& model, int64_t seed) {
  torch::manual_seed(seed);
  torch::NoGradGuard no_grad;
  const auto& g = *model.generator;
  LatentStart s;
  s.name = "far";
  s.wplus = g.BroadcastAndTruncate(
      g.Mapping(torch::randn({1, g.architecture().z_dim})));
  s.wplus = 2 * s.wplus - model.MeanLatent();
  for (auto& n : g.ZeroNoise(1)) s.noise.push_back(torch::randn_like(n));
  return s;
}

}  // namespace mg::testing
