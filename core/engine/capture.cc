#include "core/engine/capture.h"

#include <torch/torch.h>

namespace mg {

namespace {
torch::Tensor Rows(const torch::Tensor& t,
                   const std::vector<int64_t>& indices) {
  auto idx = torch::tensor(indices, torch::kLong).to(t.device());
  return t.index_select(0, idx);
}
}  // namespace

Lighting Lighting::Select(const std::vector<int64_t>& indices) const {
  Lighting out = *this;
  out.camera_pos = Rows(camera_pos, indices);
  out.light_pos = Rows(light_pos, indices);
  return out;
}

Capture Capture::Select(const std::vector<int64_t>& indices) const {
  Capture out;
  out.images = Rows(images, indices);
  out.lighting = lighting.Select(indices);
  for (int64_t i : indices) {
    if (i >= 0 && i < static_cast<int64_t>(names.size()))
      out.names.push_back(names[i]);
  }
  return out;
}

torch::Tensor ResampleImages(const torch::Tensor& images, int64_t res) {
  const int64_t h = images.size(-2), w = images.size(-1);
  if (h == res && w == res) return images;
  if (h >= res && w >= res) {
    // Area (box) filter: exact averaging of the covered source pixels.
    return torch::adaptive_avg_pool2d(images, {res, res});
  }
  namespace F = torch::nn::functional;
  auto up = F::interpolate(images, F::InterpolateFuncOptions()
                                       .size(std::vector<int64_t>{res, res})
                                       .mode(torch::kBicubic)
                                       .align_corners(false));
  return up.clamp(0, 1);
}

}  // namespace mg
