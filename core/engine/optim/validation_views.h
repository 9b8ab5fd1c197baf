// Views split off the fitted ones to decide when a latent fit has converged
// (ValidationStop, fit_stop.h): scored at every step, never fitted, so their
// error rises where the fit starts to copy the fitted photos' noise. They
// are not the user's held-out photos, whose score stays an honest check.
#pragma once

#include <torch/types.h>

#include "core/engine/capture.h"
#include "core/engine/flash_renderer.h"

namespace mg {

class ValidationViews {
 public:
  // targets: [V,3,R,R] the views' photos at the fit's resolution R.
  ValidationViews(const Lighting& lighting, const torch::Tensor& targets);

  // Per-start RMSE [B] of the renders of maps [B,9,R,R] against the photos,
  // without a graph; light_power as FlashRenderer::Render.
  torch::Tensor Score(const torch::Tensor& maps,
                      const torch::Tensor& light_power = {}) const;

 private:
  FlashRenderer renderer_;
  torch::Tensor targets_;  // [1,V,3,R,R]
};

}  // namespace mg
