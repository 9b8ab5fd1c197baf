#include "bench/mgbench/scenes.h"

#include <torch/torch.h>

#include <cmath>

#include "core/engine/flash_renderer.h"
#include "core/engine/svbrdf_maps.h"
#ifdef MG_BENCH_IO
#include "core/io/capture_io.h"
#endif

namespace mg::bench {

namespace {

// Encoded value of a linear albedo/roughness: 2 x^(1/2.2) - 1.
torch::Tensor Enc(const torch::Tensor& linear) {
  return 2 * linear.clamp(0, 1).pow(1 / 2.2) - 1;
}

// Smooth random field in [-1, 1] of side `res`: bicubic-upsampled noise.
torch::Tensor SmoothNoise(int64_t res, int64_t cells) {
  namespace F = torch::nn::functional;
  auto n = torch::rand({1, 1, cells, cells}) * 2 - 1;
  return F::interpolate(n, F::InterpolateFuncOptions()
                               .size(std::vector<int64_t>{res, res})
                               .mode(torch::kBicubic)
                               .align_corners(false))
      .clamp(-1, 1)[0][0];
}

torch::Tensor Stack(const torch::Tensor& dif_r, const torch::Tensor& dif_g,
                    const torch::Tensor& dif_b, const torch::Tensor& nx,
                    const torch::Tensor& ny, const torch::Tensor& rgh,
                    const torch::Tensor& spe_r, const torch::Tensor& spe_g,
                    const torch::Tensor& spe_b) {
  return torch::stack({Enc(dif_r), Enc(dif_g), Enc(dif_b), nx, ny, Enc(rgh),
                       Enc(spe_r), Enc(spe_g), Enc(spe_b)})
      .unsqueeze(0)
      .to(torch::kFloat32)
      .contiguous();
}

}  // namespace

Lighting SpiralLights(int64_t n, double power) {
  auto pos = torch::zeros({n, 3}, torch::kFloat64);
  const double golden = M_PI * (3 - std::sqrt(5.0));
  for (int64_t i = 0; i < n; ++i) {
    const double r = 3.5 * std::sqrt((i + 0.5) / std::max<int64_t>(n, 7));
    pos[i][0] = r * std::cos(i * golden);
    pos[i][1] = r * std::sin(i * golden);
    pos[i][2] = 16.5 + 2.0 * ((i * 37) % 11) / 10.0;
  }
  Lighting l;
  l.camera_pos = pos;
  l.light_pos = pos.clone();
  l.light_power = torch::full({3}, power, torch::kFloat64);
  l.im_size_cm = 6.848;
  return l;
}

Capture RenderScene(const torch::Tensor& maps, const Lighting& lighting) {
  torch::NoGradGuard no_grad;
  Capture c;
  c.lighting = lighting;
  FlashRenderer r(lighting, maps.size(-1), maps.options());
  c.images = r.Render(maps)[0].to(torch::kFloat32).contiguous();
  for (int64_t i = 0; i < lighting.num_views(); ++i)
    c.names.push_back(std::to_string(i));
  return c;
}

Scene InManifoldScene(const Model& model, uint64_t seed, int views) {
  torch::manual_seed(seed);
  torch::NoGradGuard no_grad;
  const auto& g = *model.generator;
  auto w = g.BroadcastAndTruncate(
      g.Mapping(torch::randn({1, g.architecture().z_dim}, g.options())));
  w = 0.5 * (w + model.MeanLatent().to(w.options()));
  std::vector<torch::Tensor> noise;
  for (auto& n : g.ZeroNoise(1)) noise.push_back(0.5 * torch::randn_like(n));
  Scene s;
  s.name = "manifold-" + std::to_string(seed);
  s.kind = "in-manifold";
  s.truth = ClampEncodedMaps(g.Synthesis(w, noise), RoughnessClamp::kLatent)
                .to(torch::kFloat32)
                .cpu();
  s.capture = RenderScene(s.truth, SpiralLights(views));
  return s;
}

std::vector<std::string> ProceduralKinds() {
  return {"diffuse", "glossy", "metallic", "normals", "stochastic"};
}

StatusOr<torch::Tensor> ProceduralMaps(const std::string& kind, int64_t res,
                                       uint64_t seed) {
  torch::manual_seed(seed);
  auto y = torch::linspace(-1, 1, res).view({res, 1}).expand({res, res});
  auto x = torch::linspace(-1, 1, res).view({1, res}).expand({res, res});
  auto full = [&](double v) { return torch::full({res, res}, v); };
  auto zero = full(0);
  if (kind == "diffuse") {  // matte paint: albedo pattern, rough, 4% spec
    auto pattern = 0.5 + 0.5 * torch::sin(5 * x) * torch::cos(4 * y);
    return Stack(0.15 + 0.6 * pattern, 0.2 + 0.3 * (1 - pattern),
                 0.1 + 0.2 * (x + 1) / 2, zero, zero, full(0.5), full(0.04),
                 full(0.04), full(0.04));
  }
  if (kind == "glossy") {  // plastic tiles: low roughness, grout lines
    auto grout =
        ((torch::sin(8 * x).abs() < 0.15) | (torch::sin(8 * y).abs() < 0.15))
            .to(torch::kFloat32);
    auto rgh = 0.12 + 0.35 * grout;
    return Stack(0.5 - 0.3 * grout, 0.1 + 0.2 * grout, 0.1 + 0.2 * grout, zero,
                 zero, rgh, full(0.3), full(0.3), full(0.3));
  }
  if (kind == "metallic") {  // brushed gold: dark diffuse, tinted specular
    auto brush = 0.05 * SmoothNoise(res, res / 2);
    return Stack(full(0.02), full(0.02), full(0.01), zero, zero, 0.25 + brush,
                 full(0.9), full(0.65), full(0.25));
  }
  if (kind == "normals") {  // embossed bumps: strong normal variation
    auto nx = 0.7 * torch::sin(6 * x) * torch::cos(3 * y);
    auto ny = 0.7 * torch::cos(6 * y) * torch::sin(3 * x);
    return Stack(full(0.4), full(0.35), full(0.3), nx, ny, full(0.3), full(0.2),
                 full(0.2), full(0.2));
  }
  if (kind == "stochastic") {  // speckled stone: per-pixel randomness
    auto base = SmoothNoise(res, 6);
    auto speck = torch::rand({res, res});
    auto dif = 0.3 + 0.15 * base + 0.25 * (speck - 0.5);
    auto rgh = 0.35 + 0.15 * torch::rand({res, res});
    auto nx = 0.15 * (torch::rand({res, res}) * 2 - 1);
    auto ny = 0.15 * (torch::rand({res, res}) * 2 - 1);
    return Stack(dif, 0.9 * dif, 0.8 * dif, nx, ny, rgh, full(0.1), full(0.1),
                 full(0.1));
  }
  return InvalidArgumentError("unknown procedural scene '" + kind +
                              "' (diffuse, glossy, metallic, normals, "
                              "stochastic)");
}

StatusOr<Scene> ProceduralScene(const std::string& kind, int64_t res, int views,
                                uint64_t seed) {
  Scene s;
  MG_ASSIGN_OR_RETURN(s.truth, ProceduralMaps(kind, res, seed));
  s.name = kind;
  s.kind = "procedural";
  s.capture = RenderScene(s.truth, SpiralLights(views));
  return s;
}

#ifdef MG_BENCH_IO
StatusOr<Scene> CaptureScene(const std::string& dir, int64_t res) {
  MG_ASSIGN_OR_RETURN(Capture c, LoadCapture(dir));
  if (c.num_views() < 3)
    return InvalidArgumentError(dir +
                                ": needs at least 3 photos to hold 2 "
                                "out, has " +
                                std::to_string(c.num_views()));
  Scene s;
  s.name = "cards-blue";
  s.kind = "capture";
  if (res > 0) c.images = ResampleImages(c.images, res);
  s.capture = std::move(c);
  return s;
}
#endif

}  // namespace mg::bench
