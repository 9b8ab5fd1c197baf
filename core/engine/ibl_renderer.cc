#include "core/engine/ibl_renderer.h"

#include <torch/torch.h>

#include <cmath>

#include "core/engine/environment_shading.h"
#include "core/engine/microfacet.h"
#include "core/engine/surface_points.h"
#include "core/engine/svbrdf_maps.h"

namespace mg {

namespace {

namespace F = torch::nn::functional;

// Room left around the circle the turning square's corners sweep.
constexpr double kFrameMargin = 1.1;

// The flash renderer's point-light shading (flash_renderer.cc) at arbitrary
// points: P (f_d + f_s) (n.l) / d^2.
torch::Tensor ShadePointLight(const SurfacePoints& p, const PointLight& light) {
  auto opts = p.position.options();
  auto pos = torch::tensor({light.position_cm[0], light.position_cm[1],
                            light.position_cm[2]},
                           opts.dtype(torch::kFloat64))
                 .to(opts)
                 .view({3, 1});
  auto power = torch::tensor({light.power[0], light.power[1], light.power[2]},
                             opts.dtype(torch::kFloat64))
                   .to(opts)
                   .view({3, 1});
  auto delta = pos - p.position;
  auto dist2 = (delta * delta).sum(0, true);
  auto l = delta / dist2.sqrt();
  auto hsum = l + p.view;
  auto h = hsum / (hsum * hsum).sum(0, true).sqrt();
  auto vh = ClampedDot(p.view, h);
  auto nv = ClampedDot(p.normal, p.view);
  auto nl = ClampedDot(p.normal, l);
  auto nh = ClampedDot(p.normal, h);
  auto alpha = p.roughness.pow(2);
  auto k = SmithK(alpha);
  auto f_spec =
      SpecularLobe(GgxD(nh, alpha), SchlickF(p.specular, FresnelWeight(vh)),
                   SmithG1(nv, k) * SmithG1(nl, k), nv, nl);
  return power * (DiffuseLobe(p.diffuse, p.specular) + f_spec) * nl / dist2;
}

// Decoded maps [1,10,H+2,W+2]: diffuse, normal xyz, roughness, specular,
// wrapped by one texel on every side so tiles join without seams.
torch::Tensor DecodedTexture(const torch::Tensor& maps) {
  const DecodedMaps m = DecodeMaps(maps);
  auto texture = torch::cat({m.diffuse, m.normal, m.roughness, m.specular}, 1);
  return F::pad(texture,
                F::PadFuncOptions({1, 1, 1, 1}).mode(torch::kCircular));
}

// Grid coordinate (align_corners = true) of the fractional part of `t` in
// a texture of `size` texels wrapped by one on each side.
torch::Tensor WrappedGrid(const torch::Tensor& t, int64_t size) {
  auto frac = t - t.floor();
  return (frac * size + 0.5) / static_cast<double>(size + 1) * 2 - 1;
}

}  // namespace

IblRenderer::IblRenderer(const EnvironmentMap* env, const IblOptions& options,
                         torch::TensorOptions tensor_options)
    : env_(env), options_(options), tensor_options_(tensor_options) {
  const double side = square_size_cm();
  const double distance = options.distance_cm > 0
                              ? options.distance_cm
                              : kFrameMargin * side / std::sqrt(2.0) /
                                    std::tan(options.fov_deg * M_PI / 360);
  camera_ = PinholeCamera::LookingAtOrigin(options.tilt_deg, distance,
                                           options.fov_deg);
  // Geometry in float64, cast once.
  auto rays = camera_.Rays(options.resolution).view({3, -1});
  auto origin = camera_.position.view({3, 1});
  auto down = rays[2] < -1e-9;  // only rays going down meet the plane ahead
  auto t = torch::where(down, -origin[2] / rays[2], torch::zeros_like(rays[2]));
  auto cast = [&](const torch::Tensor& x) {
    return x.to(tensor_options.device(), tensor_options.dtype().toScalarType());
  };
  hits_ = cast(origin + t * rays);
  view_ = cast(-rays);
  on_plane_ = down.to(tensor_options.device());
}

torch::Tensor IblRenderer::RenderLinear(const torch::Tensor& maps,
                                        double rotation_deg) const {
  TORCH_CHECK(
      maps.dim() == 4 && maps.size(0) == 1 && maps.size(1) == channels::kCount,
      "IblRenderer expects maps [1,9,H,W], got ", maps.sizes());
  const int64_t res = options_.resolution;
  auto image =
      torch::full({3, res * res}, options_.background, tensor_options_);
  // Material coordinates: the hit points turned back by the rotation.
  const double c = std::cos(rotation_deg * M_PI / 180);
  const double s = std::sin(rotation_deg * M_PI / 180);
  const double half = square_size_cm() / 2;
  auto qx = c * hits_[0] + s * hits_[1];
  auto qy = -s * hits_[0] + c * hits_[1];
  auto inside = on_plane_ & (qx.abs() <= half) & (qy.abs() <= half);
  auto idx = inside.nonzero().view(-1);
  if (idx.numel() == 0) return image.view({3, res, res});

  auto texture = DecodedTexture(maps.to(tensor_options_));
  const int64_t h = maps.size(2), w = maps.size(3);
  // Texture coordinates: columns along x, rows from the top (largest y).
  const double tiles = options_.tiles;
  auto a = (qx.index({idx}) / (2 * half) + 0.5) * tiles;
  auto b = (0.5 - qy.index({idx}) / (2 * half)) * tiles;
  auto grid = torch::stack({WrappedGrid(a, w), WrappedGrid(b, h)}, -1);
  auto texels = F::grid_sample(texture, grid.view({1, 1, -1, 2}),
                               F::GridSampleFuncOptions()
                                   .mode(torch::kBilinear)
                                   .padding_mode(torch::kBorder)
                                   .align_corners(true))
                    .view({10, -1});
  using torch::indexing::Slice;
  auto local = texels.index({Slice(3, 6)});
  local = local / local.norm(2, 0, true);
  SurfacePoints p;
  p.position = hits_.index({Slice(), idx});
  p.view = view_.index({Slice(), idx});
  p.normal = torch::stack(
      {c * local[0] - s * local[1], s * local[0] + c * local[1], local[2]});
  p.diffuse = texels.index({Slice(0, 3)});
  p.roughness = texels.index({Slice(6, 7)});
  p.specular = texels.index({Slice(7, 10)});
  auto radiance = ShadeEnvironment(*env_, p, options_.samples);
  if (options_.point_light)
    radiance = radiance + ShadePointLight(p, options_.light);
  image.index_copy_(1, idx, radiance);
  return image.view({3, res, res});
}

}  // namespace mg
