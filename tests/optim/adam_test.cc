#include "core/engine/optim/adam.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <vector>

namespace mg {
namespace {

// Adam written out from its definition (Kingma & Ba, algorithm 1), one
// float64 tensor per step; the reference the persistent mode must match.
torch::Tensor ReferenceAdam(torch::Tensor p,
                            const std::vector<torch::Tensor>& grads, double lr,
                            double b1 = 0.9) {
  const double b2 = 0.999, eps = 1e-8;
  auto m = torch::zeros_like(p), v = torch::zeros_like(p);
  for (size_t t = 1; t <= grads.size(); ++t) {
    const auto& g = grads[t - 1];
    m = b1 * m + (1 - b1) * g;
    v = b2 * v + (1 - b2) * g * g;
    auto m_hat = m / (1 - std::pow(b1, double(t)));
    auto v_hat = v / (1 - std::pow(b2, double(t)));
    p = p - lr * m_hat / (v_hat.sqrt() + eps);
  }
  return p;
}

torch::Tensor Rows(std::vector<std::vector<double>> rows) {
  std::vector<torch::Tensor> t;
  for (const auto& r : rows) t.push_back(torch::tensor(r, torch::kFloat64));
  return torch::stack(t);
}

TEST(AdamGroup, PublicModeIsAdamsFirstStepEveryTime) {
  auto p = torch::tensor({1.0, -2.0, 3.0}, torch::kFloat64).unsqueeze(0);
  p.set_requires_grad(true);
  AdamGroup adam({p}, 0.02, OptimizerMode::kPublicFreshAdam);
  for (int step = 0; step < 3; ++step) {
    auto before = p.detach().clone();
    auto g = torch::tensor({0.5, -1e-3, 4.0}, torch::kFloat64).unsqueeze(0);
    p.mutable_grad() = g;
    adam.Step();
    auto expected = before - 0.02 * g / (g.abs() + 1e-8);
    EXPECT_TRUE(torch::allclose(p.detach(), expected, 0, 1e-15)) << step;
  }
}

TEST(AdamGroup, PersistentModeMatchesTheTextbookAdam) {
  // torch's momentum decay and the project default's.
  for (double beta1 : {kTorchAdamBeta1, 0.5}) {
    SCOPED_TRACE(beta1);
    auto p = torch::tensor({{0.5, -1.0, 2.0}}, torch::kFloat64);
    auto x = p.clone().set_requires_grad(true);
    AdamGroup adam({x}, 0.05, OptimizerMode::kAdam, beta1);
    std::vector<torch::Tensor> grads;
    for (int step = 0; step < 6; ++step) {
      // Gradients whose size and sign change, so moments matter.
      grads.push_back(torch::tensor({{1.0 + step, -0.3 * step, std::cos(step)}},
                                    torch::kFloat64));
      x.mutable_grad() = grads.back().clone();
      adam.Step();
    }
    const auto expected = ReferenceAdam(p, grads, 0.05, beta1);
    EXPECT_TRUE(torch::allclose(x.detach(), expected, 0, 1e-12))
        << x << expected;
  }
}

TEST(AdamGroup, LowerMomentumDecayFollowsATurnedGradientSooner) {
  // Five steps downhill, then the gradient turns: with torch's 0.9 the old
  // direction still wins the next steps; with 0.5 the second step turns.
  auto steps_until_turned = [](double beta1) {
    auto p = torch::zeros({1, 1}, torch::kFloat64).set_requires_grad(true);
    AdamGroup adam({p}, 0.1, OptimizerMode::kAdam, beta1);
    for (int step = 0; step < 5; ++step) {
      p.mutable_grad() = torch::ones({1, 1}, torch::kFloat64);
      adam.Step();
    }
    for (int step = 1; step <= 20; ++step) {
      const double before = p.item<double>();
      p.mutable_grad() = -torch::ones({1, 1}, torch::kFloat64);
      adam.Step();
      if (p.item<double>() > before) return step;
    }
    return 0;
  };
  EXPECT_EQ(steps_until_turned(0.5), 1);
  EXPECT_GE(steps_until_turned(kTorchAdamBeta1), 4);
}

TEST(AdamGroup, PersistentMomentsShrinkStepsWhenGradientFlips) {
  // With persistent moments an alternating gradient averages out (m -> 0),
  // so later steps are smaller than lr; the fresh variant always moves lr.
  auto p = torch::zeros({1, 1}, torch::kFloat64).set_requires_grad(true);
  AdamGroup adam({p}, 0.1, OptimizerMode::kAdam);
  double last_move = 0;
  for (int step = 0; step < 20; ++step) {
    auto before = p.item<double>();
    p.mutable_grad() =
        torch::full({1, 1}, step % 2 ? -1.0 : 1.0, torch::kFloat64);
    adam.Step();
    last_move = std::abs(p.item<double>() - before);
  }
  EXPECT_LT(last_move, 0.05);
}

// Persistent Adam depends on the ratio of successive gradients, so a clip
// that rescales one step and not the other shows in the result: per-row
// clipping, a global clip over both rows and no clip give three different
// answers (the fresh mode's g/|g| would hide all three).
TEST(AdamGroup, ClipBoundsEachBatchRowSeparately) {
  const auto p0 = torch::zeros({2, 2}, torch::kFloat64);
  auto p = p0.clone().set_requires_grad(true);
  AdamGroup adam({p}, 0.1, OptimizerMode::kAdam);
  const auto big = std::vector<double>{3.0, 4.0};    // norm 5: clipped to 1
  const auto small = std::vector<double>{0.3, 0.4};  // norm 0.5: kept
  const auto g1 = Rows({big, small}), g2 = Rows({small, big});
  for (const auto& g : {g1, g2}) {
    p.mutable_grad() = g.clone();
    adam.Step(/*clip=*/1.0);
  }
  const auto clipped = Rows({{0.6, 0.8}, {0.6, 0.8}});
  const std::vector<torch::Tensor> row0 = {clipped[0], g2[0]},
                                   row1 = {g1[1], clipped[1]};
  auto expected = torch::stack(
      {ReferenceAdam(p0[0], row0, 0.1), ReferenceAdam(p0[1], row1, 0.1)});
  EXPECT_TRUE(torch::allclose(p.detach(), expected, 0, 1e-12)) << p << expected;
  auto unclipped = ReferenceAdam(p0, {g1, g2}, 0.1);
  EXPECT_GT((unclipped - expected).abs().max().item<double>(), 1e-3);
}

TEST(AdamGroup, ScheduleFactorScalesTheStepAndLeavesTheBaseRate) {
  auto p = torch::zeros({1, 3}, torch::kFloat64).set_requires_grad(true);
  AdamGroup a({p}, 0.1, OptimizerMode::kAdam);
  const auto g = torch::tensor({{1.0, -3.0, 0.2}}, torch::kFloat64);
  p.mutable_grad() = g.clone();
  a.Step(0, 0.25);
  auto expected =
      ReferenceAdam(torch::zeros({1, 3}, torch::kFloat64), {g}, 0.025);
  EXPECT_TRUE(torch::allclose(p.detach(), expected, 0, 1e-14)) << p;
  EXPECT_DOUBLE_EQ(a.lr(), 0.1);  // what checkpoints keep
}

TEST(AdamGroup, StateRoundTrips) {
  auto p = torch::zeros({1, 3}, torch::kFloat64).set_requires_grad(true);
  AdamGroup a({p}, 0.01, OptimizerMode::kAdam);
  const auto g1 = torch::tensor({{1.0, -3.0, 0.2}}, torch::kFloat64);
  const auto g2 = torch::tensor({{2.0, 0.5, 0.2}}, torch::kFloat64);
  p.mutable_grad() = g1.clone();
  a.Step();
  auto state = a.State();

  // A second group with a's state continues a's run exactly: its second
  // step is textbook Adam's second step, not a fresh first one.
  auto q = p.detach().clone().set_requires_grad(true);
  AdamGroup b({q}, 0.01, OptimizerMode::kAdam);
  b.SetState(state);
  q.mutable_grad() = g2.clone();
  b.Step();
  auto expected =
      ReferenceAdam(torch::zeros({1, 3}, torch::kFloat64), {g1, g2}, 0.01);
  EXPECT_TRUE(torch::allclose(q.detach(), expected, 0, 1e-14)) << q << expected;
  auto fresh = ReferenceAdam(p.detach(), {g2}, 0.01);
  EXPECT_GT((fresh - expected).abs().max().item<double>(), 1e-4);
}

}  // namespace
}  // namespace mg
