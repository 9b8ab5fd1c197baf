// Mirror and rotation symmetries, view order and batch independence.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/engine/flash_renderer.h"
#include "tests/render/render_test_util.h"

namespace mg {
namespace {

constexpr int64_t kRes = 12;
constexpr double kSize = 7;

torch::Tensor RandomMaps(uint64_t seed) {
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  return torch::empty({1, 9, kRes, kRes}, torch::kFloat64).uniform_(-1, 1, gen);
}

Lighting TwoViews() {
  return testing::MakeLighting({{1.5, 0.7, 15}, {-2, -1, 18}},
                               {{1.5, 0.7, 15}, {6, -4, 9}}, 1500, kSize);
}

torch::Tensor Render(const Lighting& l, const torch::Tensor& maps) {
  return FlashRenderer(l, kRes, torch::kFloat64).Render(maps);
}

// Mirroring x: flip columns, negate normal x and the lights' x.
TEST(RendererSymmetry, MirrorX) {
  const auto maps = RandomMaps(1);
  auto mirrored = maps.flip({3}).clone();
  mirrored.select(1, 3).neg_();
  Lighting l = TwoViews(), lm = TwoViews();
  lm.camera_pos.select(1, 0).neg_();
  lm.light_pos.select(1, 0).neg_();
  const auto expected = Render(l, maps).flip({4});
  EXPECT_LT((Render(lm, mirrored) - expected).abs().max().item<double>(),
            1e-12);
}

// Mirroring y: flip rows, negate normal y and the lights' y.
TEST(RendererSymmetry, MirrorY) {
  const auto maps = RandomMaps(2);
  auto mirrored = maps.flip({2}).clone();
  mirrored.select(1, 4).neg_();
  Lighting l = TwoViews(), lm = TwoViews();
  lm.camera_pos.select(1, 1).neg_();
  lm.light_pos.select(1, 1).neg_();
  const auto expected = Render(l, maps).flip({3});
  EXPECT_LT((Render(lm, mirrored) - expected).abs().max().item<double>(),
            1e-12);
}

// A quarter turn counter-clockwise: (x,y) -> (-y,x) for points and normals;
// the image turns with torch::rot90(k=1) over (H,W).
TEST(RendererSymmetry, QuarterTurn) {
  const auto maps = RandomMaps(3);
  auto turned = torch::rot90(maps, 1, {2, 3}).clone();
  turned.select(1, 3).copy_(-torch::rot90(maps, 1, {2, 3}).select(1, 4));
  turned.select(1, 4).copy_(torch::rot90(maps, 1, {2, 3}).select(1, 3));
  Lighting l = TwoViews(), lt = TwoViews();
  for (auto* pos : {&lt.camera_pos, &lt.light_pos}) {
    auto x = pos->select(1, 0).clone();
    pos->select(1, 0).copy_(-pos->select(1, 1));
    pos->select(1, 1).copy_(x);
  }
  const auto expected = torch::rot90(Render(l, maps), 1, {3, 4});
  EXPECT_LT((Render(lt, turned) - expected).abs().max().item<double>(), 1e-12);
}

TEST(RendererSymmetry, ViewOrderAndBatchAreIndependent) {
  const auto a = RandomMaps(4), b = RandomMaps(5);
  const Lighting l = TwoViews();
  const auto both = Render(l, torch::cat({a, b}));  // [2,2,3,R,R]
  EXPECT_TRUE(torch::allclose(both[0], Render(l, a)[0], 0, 1e-14));
  EXPECT_TRUE(torch::allclose(both[1], Render(l, b)[0], 0, 1e-14));
  const auto swapped = Render(l.Select({1, 0}), a);
  EXPECT_TRUE(torch::allclose(swapped[0][0], Render(l, a)[0][1], 0, 1e-14));
  EXPECT_TRUE(torch::allclose(swapped[0][1], Render(l, a)[0][0], 0, 1e-14));
}

}  // namespace
}  // namespace mg
