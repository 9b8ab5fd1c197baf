#include "core/engine/capture.h"

#include <torch/torch.h>

namespace mg {

namespace {
torch::Tensor Rows(const torch::Tensor& t,
                   const std::vector<int64_t>& indices) {
  auto idx = torch::tensor(indices, t.options().dtype(torch::kLong));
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

}  // namespace mg
