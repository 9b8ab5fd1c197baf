// The renderer against tests/fixtures/reference_render.py, an independent
// float64 numpy implementation of the public renderer
// (docs/model-format.md §6).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "core/engine/flash_renderer.h"
#include "tests/render/reference_client.h"
#include "tests/render/render_test_util.h"

namespace mg {
namespace {

using testing::HaveNumpy;
using testing::kPython;
using testing::ReferenceRender;

// Random views: collocated flashes at phone distance, and separate lights,
// some far off-axis so grazing and back-facing pixels occur.
Lighting RandomLighting(torch::Generator& gen, int64_t views) {
  auto u = [&](double lo, double hi) {
    return torch::empty({1}, torch::kFloat64)
        .uniform_(lo, hi, gen)
        .item<double>();
  };
  std::vector<std::vector<double>> cams, lights;
  for (int64_t i = 0; i < views; ++i) {
    std::vector<double> c = {u(-6, 6), u(-6, 6), u(8, 30)};
    cams.push_back(c);
    lights.push_back(
        i % 2 == 0 ? c
                   : std::vector<double>{u(-25, 25), u(-25, 25), u(0.5, 30)});
  }
  Lighting l = testing::MakeLighting(cams, lights, 1, u(4, 16));
  l.light_power = torch::empty({3}, torch::kFloat64).uniform_(300, 4000, gen);
  return l;
}

TEST(ReferenceRenderer, MatchesIndependentFloat64Reference) {
  // scripts/setup installs numpy: its absence is a failure, not a skip.
  ASSERT_TRUE(HaveNumpy()) << kPython << " with numpy is not installed";
  auto gen = at::make_generator<at::CPUGeneratorImpl>(1234);
  for (int trial = 0; trial < 3; ++trial) {
    const int64_t res = 16 + 8 * trial;
    const Lighting lighting = RandomLighting(gen, 5);
    // Random maps over the whole encoded range, normals past the unit disc.
    auto maps =
        torch::empty({2, 9, res, res}, torch::kFloat64).uniform_(-1, 1, gen);
    maps.select(1, 3).mul_(1.3);
    maps.select(1, 4).mul_(1.3);
    const auto ref =
        ReferenceRender(maps, lighting, "trial" + std::to_string(trial));
    const auto ours64 =
        FlashRenderer(lighting, res, torch::kFloat64).Render(maps);
    const auto ours32 = FlashRenderer(lighting, res, torch::kFloat32)
                            .Render(maps.to(torch::kFloat32))
                            .to(torch::kFloat64);
    const double err64 = (ours64 - ref).abs().max().item<double>();
    const double err32 = (ours32 - ref).abs().max().item<double>();
    EXPECT_LT(err64, 1e-10) << "trial " << trial;
    EXPECT_LT(err32, 3e-4) << "trial " << trial;
    // The reference really varies (not a saturated or black image).
    EXPECT_GT(ref.std().item<double>(), 0.05);
    std::printf("trial %d: res %lld, max |err| float64 %.3g, float32 %.3g\n",
                trial, static_cast<long long>(res), err64, err32);
  }
}

}  // namespace
}  // namespace mg
