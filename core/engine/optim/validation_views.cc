#include "core/engine/optim/validation_views.h"

#include <torch/torch.h>

namespace mg {

ValidationViews::ValidationViews(const Lighting& lighting,
                                 const torch::Tensor& targets)
    : renderer_(lighting, targets.size(-1), targets.options()),
      targets_(targets.unsqueeze(0)) {}

torch::Tensor ValidationViews::Score(const torch::Tensor& maps,
                                     const torch::Tensor& light_power) const {
  torch::NoGradGuard no_grad;
  const torch::Tensor renders = renderer_.Render(maps.detach(), light_power);
  return (renders - targets_).pow(2).mean({1, 2, 3, 4}).sqrt();
}

}  // namespace mg
