#include "bench/mgbench/bench_model.h"

#include <torch/torch.h>

#include <cmath>

#include "core/engine/stylegan2/random_weights.h"

namespace mg::bench {

namespace {

// torchvision VGG-19 `features.N` convolutions up to conv4_2: index, cin,
// cout.
constexpr int kVggConvs[][3] = {{0, 3, 64},     {2, 64, 64},    {5, 64, 128},
                                {7, 128, 128},  {10, 128, 256}, {12, 256, 256},
                                {14, 256, 256}, {16, 256, 256}, {19, 256, 512},
                                {21, 512, 512}};

}  // namespace

RandomModelSpec PublicSizeSpec() {
  RandomModelSpec s;
  s.resolution = 256;
  s.max_channels = 512;
  s.mapping_layers = 8;
  return s;
}

StatusOr<std::shared_ptr<Vgg19Features>> RandomVgg(uint64_t seed) {
  torch::manual_seed(seed);
  std::map<std::string, torch::Tensor> state;
  for (const auto& c : kVggConvs) {
    const std::string stem = "features." + std::to_string(c[0]);
    const double std = std::sqrt(2.0 / (9.0 * c[1]));
    state[stem + ".weight"] = torch::randn({c[2], c[1], 3, 3}) * std;
    state[stem + ".bias"] = torch::zeros({c[2]});
  }
  return Vgg19Features::FromStateDict(state, VggConvention::kTorchvision);
}

StatusOr<Model> RandomModel(const RandomModelSpec& spec) {
  stylegan2::RandomGeneratorConfig cfg;
  cfg.resolution = spec.resolution;
  cfg.max_channels = spec.max_channels;
  cfg.mapping_layers = spec.mapping_layers;
  cfg.seed = spec.seed;
  Model m;
  MG_ASSIGN_OR_RETURN(m.generator, stylegan2::Generator::FromStateDict(
                                       stylegan2::RandomStateDict(cfg)));
  m.generator_sha256 = "random-r" + std::to_string(spec.resolution) + "-c" +
                       std::to_string(spec.max_channels) + "-s" +
                       std::to_string(spec.seed);
  if (spec.vgg) {
    MG_ASSIGN_OR_RETURN(m.vgg, RandomVgg(spec.seed + 1000));
  }
  return m;
}

StatusOr<Model> LoadOrRandomModel(const std::string& dir,
                                  const RandomModelSpec& spec,
                                  std::string* note) {
  if (!dir.empty()) {
    MG_ASSIGN_OR_RETURN(Model m, LoadModel(dir));
    *note = "trained model " + dir + (m.vgg ? " with VGG-19" : " without VGG");
    return m;
  }
  *note = "random generator " + std::to_string(spec.resolution) + "^2, " +
          std::to_string(spec.max_channels) + " max channels" +
          (spec.vgg ? ", random VGG-19" : "") +
          " (no trained weights: errors are provisional)";
  return RandomModel(spec);
}

}  // namespace mg::bench
