// A model directory: the generator plus the optional public latent files and
// VGG-19 weights, with a manifest of what was found.
#pragma once

#include <torch/types.h>

#include <memory>
#include <string>
#include <vector>

#include "core/engine/status.h"
#include "core/engine/stylegan2/generator.h"
#include "core/engine/vgg19_features.h"

namespace mg {

struct ManifestEntry {
  std::string role;  // "generator", "latent_avg", "latent_const_w", ...
  std::string path;
  int64_t bytes = 0;
  std::string sha256;  // hex
};

struct Model {
  std::shared_ptr<stylegan2::Generator> generator;
  torch::Tensor latent_avg;                       // [1,L,w] or undefined
  torch::Tensor latent_const_w;                   // [1,L,w] or undefined
  std::vector<torch::Tensor> latent_const_noise;  // per noisy layer, or empty
  std::shared_ptr<Vgg19Features> vgg;             // null when absent
  std::vector<ManifestEntry> manifest;
  std::string generator_sha256;  // keys caches per model

  // latent_avg when present, else truncation.w_avg repeated: [1,L,w].
  torch::Tensor MeanLatent() const;
  bool has_specular_start() const {
    return latent_const_w.defined() && !latent_const_noise.empty();
  }
  // Where the generator's weights are.
  torch::Device device() const;
  // This model with every tensor on `device`: itself when already there,
  // else a copy (the weights are read once per device, not per job).
  Model On(torch::Device device) const;
};

// `path` is a model directory or a generator `.pth` file. Directory file
// names (all optional except the generator; see model.cc):
//   materialgan.pth, latent_avg_W+_256.pt, latent_const_W+_256.pt,
//   latent_const_N_256.pt, vgg19-dcbb9e9d.pth | vgg19.pth, vgg_conv.pt.
StatusOr<Model> LoadModel(const std::string& path);

// A W+ file ([1,L,w] tensor) checked against the generator.
StatusOr<torch::Tensor> LoadLatentFile(const std::string& path,
                                       const stylegan2::Architecture& arch);

// A noise file (list of one map per noisy layer) as [1,1,r_i,r_i] tensors.
StatusOr<std::vector<torch::Tensor>> LoadNoiseList(
    const std::string& path, const stylegan2::Architecture& arch);

}  // namespace mg
