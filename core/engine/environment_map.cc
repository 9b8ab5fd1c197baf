#include "core/engine/environment_map.h"

#include <torch/torch.h>

#include <cmath>

namespace mg {

namespace {

namespace F = torch::nn::functional;

// The irradiance map: sampled at kIrradianceHeight x 2 kIrradianceHeight
// normals from the environment averaged down to kIrradianceSourceHeight
// rows. Irradiance is a cosine-filtered (smooth) function of the normal, so
// these sizes keep its interpolation error near 0.1 %.
constexpr int64_t kIrradianceHeight = 32;
constexpr int64_t kIrradianceSourceHeight = 64;

// Repeats the last column before the first and the first after the last,
// so bilinear look-ups wrap around in azimuth.
torch::Tensor WrapColumns(const torch::Tensor& t) {
  const int64_t w = t.size(-1);
  return torch::cat({t.narrow(-1, w - 1, 1), t, t.narrow(-1, 0, 1)}, -1);
}

// Level [1,3,h,2h] box-filtered by `scale`, upsampled back to the top size
// (bilinear, wrapped in azimuth).
torch::Tensor UpsampleLevel(const torch::Tensor& level, int64_t scale) {
  if (scale == 1) return level;
  const int64_t h = level.size(2);
  const int64_t w = level.size(3);
  auto up =
      F::interpolate(WrapColumns(level),
                     F::InterpolateFuncOptions()
                         .size(std::vector<int64_t>{h * scale, (w + 2) * scale})
                         .mode(torch::kBilinear)
                         .align_corners(false));
  return up.narrow(-1, scale, w * scale);
}

// Grid coordinates (align_corners = true) of texture coordinate u in a
// wrapped image of `width` + 2 columns, and v in one of `height` rows.
torch::Tensor GridX(const torch::Tensor& u, int64_t width) {
  return (u * width + 0.5) / static_cast<double>(width + 1) * 2 - 1;
}
torch::Tensor GridY(const torch::Tensor& v, int64_t height) {
  return (v * height - 0.5) / static_cast<double>(height - 1) * 2 - 1;
}

F::GridSampleFuncOptions LookupOptions() {
  return F::GridSampleFuncOptions()
      .mode(torch::kBilinear)
      .padding_mode(torch::kBorder)
      .align_corners(true);
}

// Irradiance [1,3,h,2h] (float64) of radiance [1,3,H,2H] at the texel
// normals, by direct summation over the texels of a smaller copy. The
// weights are normalised to integrate max(n.l, 0) to exactly pi.
torch::Tensor IrradianceMap(const torch::Tensor& radiance) {
  const int64_t hs = kIrradianceSourceHeight;
  auto source = F::adaptive_avg_pool2d(
      radiance, F::AdaptiveAvgPool2dFuncOptions({hs, 2 * hs}));
  auto dirs_in = EquirectDirections(hs).view({3, -1});  // [3,T]
  auto theta = (torch::arange(hs, dirs_in.options()) + 0.5) * (M_PI / hs);
  auto texel_area = (theta.sin() * (M_PI / hs) * (M_PI / hs))
                        .view({hs, 1})
                        .expand({hs, 2 * hs})
                        .reshape({1, -1});  // [1,T]
  auto dirs_out = EquirectDirections(kIrradianceHeight).view({3, -1});
  auto weights = dirs_out.t().mm(dirs_in).clamp_min(0) * texel_area;  // [O,T]
  weights = weights * (M_PI / weights.sum(1, true));
  auto e = weights.mm(source.view({3, -1}).t());  // [O,3]
  return e.t().reshape({1, 3, kIrradianceHeight, 2 * kIrradianceHeight});
}

}  // namespace

torch::Tensor EquirectDirections(int64_t height) {
  // On the host in float64; renderers cast what they keep once.
  const auto host_opts = torch::TensorOptions().dtype(torch::kFloat64);
  auto theta = ((torch::arange(height, host_opts) + 0.5) * (M_PI / height))
                   .view({height, 1});
  auto phi = ((torch::arange(2 * height, host_opts) + 0.5) * (M_PI / height))
                 .view({1, 2 * height});
  auto s = theta.sin();
  return torch::stack(
      {s * phi.cos(), s * phi.sin(), theta.cos().expand({height, 2 * height})});
}

torch::Tensor EquirectCoords(const torch::Tensor& dirs) {
  auto theta = torch::acos(dirs[2].clamp(-1, 1));
  auto phi = torch::atan2(dirs[1], dirs[0]);
  return torch::stack(
      {torch::remainder(phi * (0.5 / M_PI), 1.0), theta * (1 / M_PI)});
}

StatusOr<EnvironmentMap> EnvironmentMap::FromRadiance(
    const torch::Tensor& radiance, torch::TensorOptions options) {
  if (radiance.dim() != 3 || radiance.size(0) != 3 ||
      radiance.size(2) != 2 * radiance.size(1) || radiance.size(1) < 8) {
    return InvalidArgumentError(
        "environment map: expected equirectangular RGB [3,H,2H] with H >= 8, "
        "got " +
        c10::str(radiance.sizes()));
  }
  auto r = radiance.detach().to(torch::kCPU, torch::kFloat64).unsqueeze(0);
  if (!torch::isfinite(r).all().item<bool>() || (r < 0).any().item<bool>()) {
    return InvalidArgumentError(
        "environment map: radiance must be finite and >= 0");
  }
  int64_t top = 1;
  while (top * 2 <= std::min(radiance.size(1), kMaxHeight)) top *= 2;
  if (top != r.size(2)) {
    r = F::adaptive_avg_pool2d(r,
                               F::AdaptiveAvgPool2dFuncOptions({top, 2 * top}));
  }
  EnvironmentMap env;
  env.height_ = top;
  std::vector<torch::Tensor> levels;
  auto level = r;
  for (int64_t scale = 1; scale <= top; scale *= 2) {
    levels.push_back(UpsampleLevel(level, scale));
    if (scale < top) level = F::avg_pool2d(level, F::AvgPool2dFuncOptions(2));
  }
  env.num_levels_ = static_cast<int64_t>(levels.size());
  auto cast = [&](const torch::Tensor& t) {
    return t.to(options.device(), options.dtype().toScalarType());
  };
  env.levels_ = cast(WrapColumns(torch::stack(levels, 2)));
  env.irradiance_ = cast(WrapColumns(IrradianceMap(r)));
  return env;
}

torch::Tensor EnvironmentMap::Radiance(const torch::Tensor& dirs,
                                       const torch::Tensor& lod) const {
  auto uv = EquirectCoords(dirs);
  auto z = (lod / static_cast<double>(num_levels_ - 1)).clamp(0, 1) * 2 - 1;
  auto grid =
      torch::stack({GridX(uv[0], 2 * height_), GridY(uv[1], height_), z}, -1);
  auto out = F::grid_sample(levels_, grid.view({1, 1, 1, -1, 3}),
                            LookupOptions());  // [1,3,1,1,P]
  return out.view({3, -1});
}

torch::Tensor EnvironmentMap::Irradiance(const torch::Tensor& normals) const {
  auto uv = EquirectCoords(normals);
  const int64_t h = irradiance_.size(2);
  auto grid = torch::stack({GridX(uv[0], 2 * h), GridY(uv[1], h)}, -1);
  auto out = F::grid_sample(irradiance_, grid.view({1, 1, -1, 2}),
                            LookupOptions());  // [1,3,1,P]
  return out.view({3, -1});
}

double EnvironmentMap::EquatorTexelSolidAngle() const {
  return M_PI * M_PI / static_cast<double>(height_ * height_);
}

}  // namespace mg
