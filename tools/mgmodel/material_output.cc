#include "tools/mgmodel/material_output.h"

#include <torch/torch.h>

#include <cstdio>

#include "core/engine/svbrdf_maps.h"
#include "core/io/image_io.h"
#include "core/io/map_io.h"

namespace mgmodel {

int Fail(const mg::Status& status) {
  std::fprintf(stderr, "mgmodel: %s\n", status.ToString().c_str());
  return 1;
}

mg::FlashRenderer MakeFlashRenderer(int64_t resolution, double light_power) {
  constexpr double kImSizeCm = 10.88;  // 17 cm * 1024 / 1600
  constexpr double kHeightCm = 17.0;
  mg::Lighting lighting;
  lighting.camera_pos =
      torch::tensor({0.0, 0.0, kHeightCm}, torch::kFloat64).view({1, 3});
  lighting.light_pos = lighting.camera_pos.clone();
  lighting.light_power = torch::full({3}, light_power, torch::kFloat64);
  lighting.im_size_cm = kImSizeCm;
  return mg::FlashRenderer(lighting, resolution);
}

mg::Status WriteMaps(const torch::Tensor& raw, const std::string& dir) {
  if (raw.size(1) != mg::channels::kCount) {
    return mg::InvalidArgumentError(
        "the generator has " + std::to_string(raw.size(1)) +
        " output channels; SVBRDF maps need 9 (use --raw)");
  }
  return mg::WriteMapPngs(
      mg::ClampEncodedMaps(raw.detach(), mg::RoughnessClamp::kLatent), dir);
}

mg::StatusOr<torch::Tensor> WriteMaterial(const torch::Tensor& raw,
                                          const mg::FlashRenderer& renderer,
                                          const std::string& dir) {
  MG_RETURN_IF_ERROR(WriteMaps(raw, dir));
  torch::NoGradGuard no_grad;
  const torch::Tensor maps =
      mg::ClampEncodedMaps(raw, mg::RoughnessClamp::kLatent);  // [1,9,H,W]
  const torch::Tensor render = renderer.Render(maps)[0][0];    // [3,H,W]
  MG_RETURN_IF_ERROR(mg::WritePng(dir + "/render.png", render));
  // Display encodings of docs/model-format.md §3.4: (t + 1) / 2, normals
  // as (n + 1) / 2.
  const torch::Tensor m = maps[0];
  auto shown = [](const torch::Tensor& t) { return ((t + 1) / 2).clamp(0, 1); };
  const torch::Tensor normal = mg::ReconstructNormal(
      m.slice(0, mg::channels::kNormal, mg::channels::kNormal + 2).unsqueeze(0),
      0.0)[0];
  return torch::cat(
      {render, shown(m.slice(0, 0, 3)), shown(normal),
       shown(m.slice(0, 5, 6)).expand({3, -1, -1}), shown(m.slice(0, 6, 9))},
      2);
}

mg::Status WriteMosaic(const std::vector<torch::Tensor>& rows,
                       const std::string& path) {
  return mg::WritePng(path, torch::cat(rows, 1));
}

}  // namespace mgmodel
