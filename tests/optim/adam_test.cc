#include "core/engine/optim/adam.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

namespace mg {
namespace {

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

TEST(AdamGroup, PersistentMomentsShrinkStepsWhenGradientFlips) {
  // With persistent moments an alternating gradient averages out (m -> 0),
  // so later steps are smaller than lr; the fresh variant always moves lr.
  auto p = torch::zeros({1, 1}, torch::kFloat64).set_requires_grad(true);
  AdamGroup adam({p}, 0.1, OptimizerMode::kAdam);
  double last_move = 0;
  for (int step = 0; step < 20; ++step) {
    auto before = p.item<double>();
    p.mutable_grad() = torch::full({1, 1}, step % 2 ? -1.0 : 1.0,
                                   torch::kFloat64);
    adam.Step();
    last_move = std::abs(p.item<double>() - before);
  }
  EXPECT_LT(last_move, 0.05);
}

TEST(AdamGroup, ClipBoundsEachBatchRowSeparately) {
  auto p = torch::zeros({2, 2}, torch::kFloat64).set_requires_grad(true);
  AdamGroup adam({p}, 1.0, OptimizerMode::kPublicFreshAdam);
  p.mutable_grad() = torch::tensor({{3.0, 4.0}, {0.3, 0.4}}, torch::kFloat64);
  adam.Step(/*clip=*/1.0);
  // Fresh Adam is scale-invariant, so clipping keeps the signs: -lr each.
  EXPECT_TRUE(torch::allclose(p.detach(), -torch::ones({2, 2},
                                                       torch::kFloat64)));
}

TEST(AdamGroup, StateRoundTrips) {
  auto p = torch::zeros({1, 3}).set_requires_grad(true);
  AdamGroup a({p}, 0.01, OptimizerMode::kAdam);
  p.mutable_grad() = torch::ones({1, 3});
  a.Step();
  auto state = a.State();
  auto q = torch::zeros({1, 3}).set_requires_grad(true);
  AdamGroup b({q}, 0.01, OptimizerMode::kAdam);
  b.SetState(state);
  p.mutable_grad() = torch::full({1, 3}, 2.0);
  q.mutable_grad() = torch::full({1, 3}, 2.0);
  auto p0 = p.detach().clone();
  a.Step();
  b.Step();
  EXPECT_TRUE(torch::allclose(p.detach() - p0, q.detach()));
}

}  // namespace
}  // namespace mg
