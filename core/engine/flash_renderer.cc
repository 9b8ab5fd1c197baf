#include "core/engine/flash_renderer.h"

#include <torch/torch.h>

#include "core/engine/microfacet.h"
#include "core/engine/svbrdf_maps.h"

namespace mg {

namespace {

// Unit vectors from the pixels p [1,3,H,W] to points [N,3] -> [N,3,H,W]
// (no epsilon, as the public code), with the squared distances [N,1,H,W].
std::pair<torch::Tensor, torch::Tensor> DirectionsTo(
    const torch::Tensor& points, const torch::Tensor& pixels) {
  auto delta = points.view({-1, 3, 1, 1}) - pixels;  // [N,3,H,W]
  auto dist2 = (delta * delta).sum(1, true);         // [N,1,H,W]
  return {delta / dist2.sqrt(), dist2};
}

// Pixel centres on the z = 0 plane: x right, y up, row 0 at the top.
torch::Tensor PixelPositions(int64_t res, double im_size,
                             torch::TensorOptions opts) {
  auto k = torch::arange(res, opts);
  auto c = ((k + 0.5) / static_cast<double>(res) - 0.5) * im_size;  // [R]
  auto x = c.view({1, res}).expand({res, res});
  auto y = -c.view({res, 1}).expand({res, res});
  auto z = torch::zeros({res, res}, opts);
  return torch::stack({x, y, z}).unsqueeze(0);  // [1,3,R,R]
}

torch::Tensor Dot(const torch::Tensor& a, const torch::Tensor& b) {
  return (a * b).sum(-3, true).clamp_min(0);
}

}  // namespace

torch::Tensor GammaEncode(const torch::Tensor& linear) {
  return linear.clamp(1e-6, 1).pow(1 / 2.2);
}

FlashRenderer::FlashRenderer(const Lighting& lighting, int64_t resolution,
                             torch::TensorOptions options)
    : resolution_(resolution) {
  // Geometry in float64, then cast once: it never changes across steps.
  auto f64 = torch::TensorOptions().dtype(torch::kFloat64);
  auto pixels = PixelPositions(resolution, lighting.im_size_cm, f64);
  auto cam = lighting.camera_pos.to(torch::kFloat64).cpu();
  auto light = lighting.light_pos.to(torch::kFloat64).cpu();
  auto [v, unused_cam_dist2] = DirectionsTo(cam, pixels);
  auto [l, light_dist2] = DirectionsTo(light, pixels);
  auto hsum = l + v;
  auto h = hsum / (hsum * hsum).sum(1, true).sqrt();
  auto vh = (v * h).sum(1, true).clamp_min(0);  // [N,1,H,W]
  auto fresnel_w = FresnelWeight(vh);

  auto cast = [&](const torch::Tensor& t) {
    return t.to(options.dtype()).to(options.device());
  };
  view_dir_ = cast(v);
  light_dir_ = cast(l);
  half_dir_ = cast(h);
  fresnel_w_ = cast(fresnel_w);
  inv_dist2_ = cast(1.0 / light_dist2);
  light_power_ = cast(lighting.light_power.to(torch::kFloat64).cpu());
}

torch::Tensor FlashRenderer::RenderLinear(
    const torch::Tensor& maps, const torch::Tensor& light_power) const {
  TORCH_CHECK(maps.dim() == 4 && maps.size(1) == channels::kCount &&
                  maps.size(2) == resolution_ && maps.size(3) == resolution_,
              "FlashRenderer expects maps [B,9,", resolution_, ",", resolution_,
              "], got ", maps.sizes());
  const DecodedMaps m = DecodeMaps(maps);
  // Per-pixel terms [B,1,C,H,W] against per-view geometry [1,N,C,H,W].
  auto n = m.normal.unsqueeze(1);
  auto diffuse = m.diffuse.unsqueeze(1);
  auto specular = m.specular.unsqueeze(1);
  auto alpha = m.roughness.unsqueeze(1).pow(2);  // GGX alpha = r^2

  auto nv = Dot(n, view_dir_.unsqueeze(0));  // [B,N,1,H,W]
  auto nl = Dot(n, light_dir_.unsqueeze(0));
  auto nh = Dot(n, half_dir_.unsqueeze(0));

  auto D = GgxD(nh, alpha);
  auto F = SchlickF(specular, fresnel_w_.unsqueeze(0));
  auto k = SmithK(alpha);
  auto G = SmithG1(nv, k) * SmithG1(nl, k);
  auto f_spec = SpecularLobe(D, F, G, nv, nl);
  auto f_diff = DiffuseLobe(diffuse, specular);

  const torch::Tensor& power =
      light_power.defined() ? light_power : light_power_;
  // [3] shared by the batch, or [B,3] per start (optimised light).
  auto pw = power.dim() == 1 ? power.view({1, 1, 3, 1, 1})
                             : power.view({-1, 1, 3, 1, 1});
  return pw * (f_diff + f_spec) * nl * inv_dist2_.unsqueeze(0);
}

torch::Tensor FlashRenderer::Render(const torch::Tensor& maps,
                                    const torch::Tensor& light_power) const {
  return GammaEncode(RenderLinear(maps, light_power));
}

}  // namespace mg
