// Renderer values that can be derived by hand.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "core/engine/flash_renderer.h"
#include "tests/render/render_test_util.h"

namespace mg {
namespace {

using testing::ConstantMaps;
using testing::EncodeGamma;
using testing::MakeLighting;
using testing::PixelCentre;

// Flat patch, albedo 0.5, specular albedo 0, roughness 1, under a
// collocated flash at height h above the centre. With v = l everywhere,
// h = l, so n.v = n.l = n.h = c = h / d and v.h = 1. Then
//   D = a^2 / (pi (c^2 a^2 + 1 - c^2)^2 + 1e-6) with a = r^2 = 1 -> 1/(pi+1e-6)
//   F = 0 + 1 * 2^(-5.55473 - 6.98316)            (Fresnel floor at v.h = 1)
//   G = (c / (c (1 - k) + k))^2, k = 1/2 + 1e-6
//   I = P c / d^2 (rho / pi + D F G / (4 c^2 + 1e-6)),
// the Lambertian term P rho cos / (pi d^2) plus a small Fresnel floor.
TEST(ClosedForm, LambertianPatchUnderOverheadFlash) {
  const int64_t res = 5;
  const double size = 6, height = 10, power = 100, rho = 0.5;
  const Lighting lighting =
      MakeLighting({{0, 0, height}}, {{0, 0, height}}, power, size);
  const double t_rho = EncodeGamma(rho);
  const auto maps =
      ConstantMaps({t_rho, t_rho, t_rho, 0, 0, 1, -1, -1, -1}, res);
  for (auto dtype : {torch::kFloat64, torch::kFloat32}) {
    const FlashRenderer renderer(lighting, res, dtype);
    const auto out = renderer.Render(maps.to(dtype)).to(torch::kFloat64);
    ASSERT_EQ(out.sizes(), (std::vector<int64_t>{1, 1, 3, res, res}));
    const double tol = dtype == torch::kFloat64 ? 1e-12 : 2e-6;
    for (int64_t i = 0; i < res; ++i) {
      for (int64_t j = 0; j < res; ++j) {
        const double x = PixelCentre(j, res, size);
        const double y = -PixelCentre(i, res, size);
        const double d2 = x * x + y * y + height * height;
        const double c = height / std::sqrt(d2);
        const double D = 1 / (M_PI + 1e-6);
        const double F = std::pow(2.0, -5.55473 - 6.98316);
        const double k = 0.5 + 1e-6;
        const double g1 = c / (c * (1 - k) + k);
        const double linear =
            power * c / d2 *
            (rho / M_PI + D * F * g1 * g1 / (4 * c * c + 1e-6));
        for (int64_t ch = 0; ch < 3; ++ch) {
          EXPECT_NEAR(out[0][0][ch][i][j].item<double>(),
                      std::pow(linear, 1 / 2.2), tol)
              << "pixel " << i << "," << j;
        }
      }
    }
  }
}

// The diffuse term alone is the textbook Lambertian value: with specular
// albedo 0 the Fresnel floor 2^-12.54 ~ 1.7e-4 bounds the specular share.
TEST(ClosedForm, LambertianShareDominates) {
  const int64_t res = 3;
  const double height = 8, power = 200, rho = 0.3;
  const Lighting lighting =
      MakeLighting({{0, 0, height}}, {{0, 0, height}}, power, 3);
  const double t = EncodeGamma(rho);
  const FlashRenderer renderer(lighting, res, torch::kFloat64);
  const auto linear =
      renderer.RenderLinear(ConstantMaps({t, t, t, 0, 0, 1, -1, -1, -1}, res));
  const double centre = linear[0][0][0][1][1].item<double>();
  const double lambert = power * rho / M_PI / (height * height);
  EXPECT_NEAR(centre / lambert, 1.0, 1e-3);
  EXPECT_GT(centre, lambert);  // the specular floor only adds light
}

struct PeakCase {
  int64_t row, col;  // pixel whose centre is the mirror point
  bool collocated;
};

// A flat, nearly mirror-like, black-diffuse patch: the highlight sits where
// the half vector equals the normal. A collocated flash mirrors onto the
// point below it; a camera at (0,0,H) and light at (X,Y,H) onto (X/2,Y/2).
TEST(ClosedForm, SpecularPeakAtMirrorPoint) {
  const int64_t res = 65;
  const double size = 10, height = 20;
  const double rough = EncodeGamma(0.1);  // r = 0.1, alpha = 0.01
  const auto maps = ConstantMaps({-1, -1, -1, 0, 0, rough, 1, 1, 1}, res);
  for (const PeakCase& pc : {PeakCase{20, 45, false}, PeakCase{50, 10, true},
                             PeakCase{5, 60, true}, PeakCase{32, 32, false}}) {
    const double x = PixelCentre(pc.col, res, size);
    const double y = -PixelCentre(pc.row, res, size);
    const Lighting lighting =
        pc.collocated
            ? MakeLighting({{x, y, height}}, {{x, y, height}}, 1000, size)
            : MakeLighting({{0, 0, height}}, {{2 * x, 2 * y, height}}, 1000,
                           size);
    const FlashRenderer renderer(lighting, res, torch::kFloat64);
    const auto image = renderer.RenderLinear(maps)[0][0][0];  // [R,R]
    const int64_t peak = image.argmax().item<int64_t>();
    EXPECT_EQ(peak / res, pc.row) << "collocated=" << pc.collocated;
    EXPECT_EQ(peak % res, pc.col) << "collocated=" << pc.collocated;
  }
}

// The output encoding: clamp(I, 1e-6, 1)^(1/2.2).
TEST(ClosedForm, GammaEncodeClampsAndEncodes) {
  const auto x = torch::tensor({0.0, 1e-9, 0.25, 1.0, 7.0}, torch::kFloat64);
  const auto y = GammaEncode(x);
  EXPECT_DOUBLE_EQ(y[0].item<double>(), std::pow(1e-6, 1 / 2.2));
  EXPECT_DOUBLE_EQ(y[1].item<double>(), std::pow(1e-6, 1 / 2.2));
  EXPECT_DOUBLE_EQ(y[2].item<double>(), std::pow(0.25, 1 / 2.2));
  EXPECT_DOUBLE_EQ(y[3].item<double>(), 1.0);
  EXPECT_DOUBLE_EQ(y[4].item<double>(), 1.0);
}

}  // namespace
}  // namespace mg
