// The MaterialGAN variables (W+ and per-layer noise) of a batch of starts and
// the loss of their renders: maps = clamp(G(W+, noise)) as the public
// latent_to_textures, rendered under the capture's lights.
#pragma once

#include <torch/types.h>

#include <string>
#include <vector>

#include "core/engine/flash_renderer.h"
#include "core/engine/optim/fit_loop.h"
#include "core/engine/optim/image_loss.h"
#include "core/engine/optim/validation_views.h"
#include "core/engine/stylegan2/generator.h"

namespace mg {

struct LatentStart {
  std::string name;                  // "mean", "specular", "random"
  torch::Tensor wplus;               // [1,L,w]
  std::vector<torch::Tensor> noise;  // per noisy layer [1,1,r,r]
  torch::Tensor light_power;         // [3] carried from a trial; undefined =
                                     // the problem's initial light
};

class LatentProblem {
 public:
  // light_power: initial [3] for starts that carry none; optimised per start
  // when optimize_light. validation: views each step's maps are also scored
  // on (LossTerms::validation); null for none.
  LatentProblem(const stylegan2::Generator& generator,
                const FlashRenderer& renderer, const ImageLoss& loss,
                const std::vector<LatentStart>& starts,
                const torch::Tensor& light_power, bool optimize_light,
                const ValidationViews* validation = nullptr);

  FitProblem& problem() { return problem_; }
  // [B,9,R,R] clamped encoded maps; gradients reach the groups `phase` steps.
  torch::Tensor Maps(Phase phase = Phase::kJoint) const;
  // Detached copy of one start, with its light when optimised.
  LatentStart Extract(int64_t b) const;
  torch::Tensor LightPower(int64_t b) const;  // [3]
  std::string start_names() const;

 private:
  const stylegan2::Generator& generator_;
  const FlashRenderer& renderer_;
  const ImageLoss& loss_;
  const ValidationViews* validation_;
  std::vector<std::string> names_;
  torch::Tensor wplus_;               // [B,L,w] leaf
  std::vector<torch::Tensor> noise_;  // [B,1,r,r] leaves
  torch::Tensor light_;               // [B,3] leaf when optimised
  FitProblem problem_;
};

}  // namespace mg
