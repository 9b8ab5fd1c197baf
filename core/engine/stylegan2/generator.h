// StyleGAN2 (config F, skip architecture) generator of MaterialGAN, built
// from a public `materialgan.pth` state dict with its architecture inferred
// from the tensor shapes. Weights are frozen: gradients reach only the
// explicit inputs (W+ and the noise maps).
#pragma once

#include <torch/types.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/engine/status.h"

namespace mg::stylegan2 {

using StateDict = std::map<std::string, torch::Tensor>;

struct Architecture {
  int resolution = 0;               // output side, e.g. 256
  int num_ws = 0;                   // W+ rows, e.g. 14
  int w_dim = 0;                    // e.g. 512
  int z_dim = 0;                    // e.g. 512
  int image_channels = 0;           // e.g. 9
  int mapping_layers = 0;           // e.g. 8
  int mapping_width = 0;            // inner dense width (docs/model-format.md)
  std::vector<int> block_channels;  // per resolution 4, 8, ..., e.g. 512..128
  std::vector<int> noise_resolutions;  // per noisy layer i, e.g. 4,8,8,...,256
  int64_t parameter_count = 0;
};

class Generator {
 public:
  // Validates every key and shape; errors name the key, expected and actual.
  static StatusOr<std::shared_ptr<Generator>> FromStateDict(
      const StateDict& state);

  const Architecture& architecture() const;

  // z [B,z_dim] -> w [B,w_dim].
  torch::Tensor Mapping(const torch::Tensor& z) const;
  // w [B,w_dim] -> W+ [B,num_ws,w_dim] through truncation (psi 1).
  torch::Tensor BroadcastAndTruncate(const torch::Tensor& w) const;
  // Checks the Synthesis inputs: W+ [B,num_ws,w_dim], one noise map
  // [B or 1,1,r_i,r_i] per noisy layer i (list index i drives layer i).
  Status ValidateInputs(const torch::Tensor& wplus,
                        const std::vector<torch::Tensor>& noises) const;
  // W+ [B,num_ws,w_dim], noises[i] [B or 1,1,r_i,r_i] -> raw [B,C,res,res].
  // Inputs that fail ValidateInputs throw c10::Error.
  torch::Tensor Synthesis(const torch::Tensor& wplus,
                          const std::vector<torch::Tensor>& noises) const;

  // truncation.w_avg repeated over the rows: [1,num_ws,w_dim].
  torch::Tensor MeanLatent() const;
  // Zero noise maps [batch,1,r_i,r_i] for every noisy layer.
  std::vector<torch::Tensor> ZeroNoise(int64_t batch) const;

  // Moves weights to a device/dtype (e.g. kFloat64 for gradient checks).
  void To(torch::TensorOptions options);
  // A copy with its weights on `device`; this generator is left as it is.
  std::shared_ptr<Generator> CopyTo(torch::Device device) const;
  torch::TensorOptions options() const;

  // Every internal weight tensor (frozen: none requires grad).
  std::vector<torch::Tensor> Weights() const;

  ~Generator();

 private:
  struct Impl;
  explicit Generator(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace mg::stylegan2
