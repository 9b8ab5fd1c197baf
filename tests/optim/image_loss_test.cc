#include "core/engine/optim/image_loss.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/engine/flash_renderer.h"

namespace mg {
namespace {

std::shared_ptr<Vgg19Features> RandomVgg() {
  return Vgg19Features::FromStateDict(
             Vgg19Features::RandomStateDict(7, VggConvention::kTorchvision),
             VggConvention::kTorchvision)
      .value();
}

// docs/model-format.md §5.1's formula written out plainly, for one start's
// renders [N,3,R,R]: one mean over all layers and images of
// (w_j (F_j - F'_j))^2.
torch::Tensor PlainVggTerm(const Vgg19Features& vgg,
                           const torch::Tensor& renders,
                           const torch::Tensor& targets,
                           const std::vector<double>& w) {
  const auto f = vgg.Extract(renders), g = vgg.Extract(targets);
  torch::Tensor sum = torch::zeros({});
  int64_t count = 0;
  for (size_t j = 0; j < f.size(); ++j) {
    sum = sum + (w[j] * (f[j] - g[j])).pow(2).sum();
    count += f[j].numel();
  }
  return sum / static_cast<double>(count);
}

struct Scene {
  torch::Tensor targets;  // [N,3,R,R], gamma-encoded
  torch::Tensor linear;   // [B,N,3,R,R], renders before gamma
};

Scene RandomScene(int64_t batch, int64_t views) {
  torch::manual_seed(11);
  Scene s;
  s.targets = torch::rand({views, 3, 32, 32}) * 0.8 + 0.1;
  s.linear = torch::rand({batch, views, 3, 32, 32}) * 0.8 + 0.1;
  return s;
}

TEST(ImageLoss, VggTermIsThePublicFormulaPerStartWithItsGradient) {
  const auto vgg = RandomVgg();
  const Scene s = RandomScene(2, 3);
  ImageLossOptions o;
  ImageLoss loss(s.targets, vgg, o);
  const auto x = s.linear.clone().set_requires_grad(true);
  const LossTerms t = loss(x, Phase::kNoise);
  t.total.sum().backward();

  const auto y = s.linear.clone().set_requires_grad(true);
  const auto encoded = GammaEncode(y);
  torch::Tensor plain_total = torch::zeros({});
  for (int64_t b = 0; b < 2; ++b) {
    const auto vgg_b =
        PlainVggTerm(*vgg, encoded[b], s.targets, o.weights_noise);
    EXPECT_NEAR(t.vgg[b].item<double>(), vgg_b.item<double>(),
                1e-5 * vgg_b.item<double>());
    const auto mse_b = (encoded[b] - s.targets).pow(2).mean();
    EXPECT_NEAR(t.mse[b].item<double>(), mse_b.item<double>(), 1e-7);
    plain_total = plain_total + mse_b + o.vgg_weight * vgg_b;
  }
  plain_total.backward();
  const double rel =
      ((x.grad() - y.grad()).norm() / y.grad().norm()).item<double>();
  EXPECT_LT(rel, 1e-4);
}

TEST(ImageLoss, EachPhaseUsesItsOwnLayerWeights) {
  const auto vgg = RandomVgg();
  const Scene s = RandomScene(1, 2);
  ImageLossOptions o;
  ImageLoss loss(s.targets, vgg, o);
  const auto encoded = GammaEncode(s.linear[0]);
  for (Phase phase : {Phase::kWPlus, Phase::kNoise}) {
    const auto& w = phase == Phase::kNoise ? o.weights_noise : o.weights_wplus;
    const double expected =
        PlainVggTerm(*vgg, encoded, s.targets, w).item<double>();
    EXPECT_NEAR(loss(s.linear, phase).vgg[0].item<double>(), expected,
                1e-5 * expected);
  }
}

TEST(ImageLoss, TrailingZeroLayerWeightsKeepThePublicValue) {
  const auto vgg = RandomVgg();
  const Scene s = RandomScene(1, 2);
  ImageLossOptions o;
  o.weights_wplus = {0.5, 0.25, 0, 0};  // VGG stops after relu1_2
  o.weights_noise = {0, 0, 0, 0};       // no VGG at all in this phase
  ImageLoss loss(s.targets, vgg, o);
  const auto encoded = GammaEncode(s.linear[0]);
  const double expected =
      PlainVggTerm(*vgg, encoded, s.targets, o.weights_wplus).item<double>();
  EXPECT_NEAR(loss(s.linear, Phase::kWPlus).vgg[0].item<double>(), expected,
              1e-5 * expected);
  const LossTerms noise = loss(s.linear, Phase::kNoise);
  EXPECT_EQ(noise.vgg[0].item<double>(), 0);
  EXPECT_EQ(noise.total[0].item<double>(), noise.mse[0].item<double>());
}

TEST(ImageLoss, WithoutVggTheTotalIsTheMse) {
  const Scene s = RandomScene(1, 2);
  ImageLoss loss(s.targets, nullptr, ImageLossOptions());
  const LossTerms t = loss(s.linear, Phase::kWPlus);
  EXPECT_EQ(t.vgg.item<double>(), 0);
  EXPECT_EQ(t.total.item<double>(), t.mse.item<double>());
}

TEST(ImageLoss, SampledVggViewsAverageToTheFullTerm) {
  const auto vgg = RandomVgg();
  const Scene s = RandomScene(1, 2);
  ImageLossOptions all;
  const double full = ImageLoss(s.targets, vgg, all)(s.linear, Phase::kWPlus)
                          .vgg.item<double>();
  ImageLossOptions one = all;
  one.vgg_views = 1;
  ImageLoss sampled(s.targets, vgg, one);
  const auto encoded = GammaEncode(s.linear[0]);
  // Each draw is one of the two single-view terms; both must occur, and
  // their mean is the full term.
  std::vector<double> singles;
  for (int v = 0; v < 2; ++v) {
    singles.push_back(PlainVggTerm(*vgg, encoded.narrow(0, v, 1),
                                   s.targets.narrow(0, v, 1), all.weights_wplus)
                          .item<double>());
  }
  EXPECT_NEAR((singles[0] + singles[1]) / 2, full, 1e-5 * full);
  torch::manual_seed(3);
  int hits[2] = {0, 0};
  for (int i = 0; i < 40; ++i) {
    const double d = sampled(s.linear, Phase::kWPlus).vgg.item<double>();
    for (int v = 0; v < 2; ++v) {
      if (std::abs(d - singles[v]) < 1e-5 * singles[v]) ++hits[v];
    }
  }
  EXPECT_GT(hits[0], 5);
  EXPECT_GT(hits[1], 5);
  EXPECT_EQ(hits[0] + hits[1], 40);
}

}  // namespace
}  // namespace mg
