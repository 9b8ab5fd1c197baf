#include "core/engine/surface_points.h"

#include <torch/torch.h>

namespace mg {

torch::Tensor ClampedDot(const torch::Tensor& a, const torch::Tensor& b) {
  return (a * b).sum(0, true).clamp_min(0);
}

}  // namespace mg
