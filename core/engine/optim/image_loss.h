// Loss of renders against the target photos: MSE in the gamma-encoded space
// plus lambda times the VGG feature loss (public form, docs/model-format.md
// §5.1): (1/M) sum_j w_j^2 sum (F_j(render) - F_j(target))^2, M = N * sum_j
// |F_j|.
#pragma once

#include <torch/types.h>

#include <memory>
#include <vector>

#include "core/engine/optim/fit_loop.h"
#include "core/engine/vgg19_features.h"

namespace mg {

struct ImageLossOptions {
  double vgg_weight = 0.1;
  std::vector<double> weights_wplus = {1 / 14., 1 / 14., 4 / 14., 8 / 14.};
  std::vector<double> weights_noise = {8 / 19., 8 / 19., 2 / 19., 1 / 19.};
  // Gradient leak below the renderer's black clamp, so pixels rendered
  // black still learn (0 = the public hard clamp).
  double black_leak = 0;
  // Views sampled per evaluation for the VGG term (0 = all): an unbiased
  // estimate of the full term at a fraction of VGG's cost.
  int vgg_views = 0;
};

class ImageLoss {
 public:
  // targets: [N,3,R,R] in [0,1]; vgg may be null (MSE only).
  ImageLoss(torch::Tensor targets, std::shared_ptr<Vgg19Features> vgg,
            ImageLossOptions options);

  // renders_linear: [B,N,3,R,R] before clamp/gamma. Per-start terms [B].
  LossTerms operator()(const torch::Tensor& renders_linear, Phase phase) const;

  bool uses_vgg() const { return vgg_ != nullptr && options_.vgg_weight > 0; }

 private:
  torch::Tensor targets_;  // [N,3,R,R]
  std::shared_ptr<Vgg19Features> vgg_;
  std::vector<torch::Tensor> target_features_;  // computed once per job
  int64_t feature_count_ = 0;                   // sum_j |F_j| per image
  ImageLossOptions options_;
};

// clamp(x, 1e-6, 1)^(1/2.2) with an optional gradient leak outside the clamp.
torch::Tensor GammaEncodeLeaky(const torch::Tensor& linear, double leak);

}  // namespace mg
