#include "core/engine/optim/fit_stop.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

namespace mg {
namespace {

TEST(PhaseStallTest, ComparesEachPhaseWithItself) {
  PhaseStallTest t(/*window=*/5, /*rel_tolerance=*/1e-3);
  // W+ losses fall steadily; noise losses are flat and lower. Compared
  // across phases the flat noise losses would look like a stall.
  for (int i = 0; i < 40; ++i)
    t.Add(i % 2 ? Phase::kNoise : Phase::kWPlus, i % 2 ? 0.5 : 2.0 - 0.01 * i);
  EXPECT_FALSE(t.AllStalled());
  for (int i = 0; i < 12; ++i) t.Add(Phase::kWPlus, 1.0);  // W+ flat now
  EXPECT_TRUE(t.AllStalled());
}

TEST(PhaseStallTest, NeedsAWindowOfHistoryAndSomeData) {
  PhaseStallTest t(5, 1e-3);
  EXPECT_FALSE(t.AllStalled());
  for (int i = 0; i < 5; ++i) t.Add(Phase::kPixels, 1.0);
  EXPECT_FALSE(t.AllStalled());  // 5 losses: nothing 5 steps before yet
  t.Add(Phase::kPixels, 1.0);
  EXPECT_TRUE(t.AllStalled());
}

// A latent-like problem: the W+ phase's loss 1 + x^2 keeps falling while
// the noise phase's is a constant 0.5 (other VGG weights, another level).
struct TwoPhases {
  torch::Tensor x = torch::full({1, 1}, 10.0).set_requires_grad(true);
  torch::Tensor y = torch::zeros({1, 1}).set_requires_grad(true);
  double noise_level = 0.5;
  bool wplus_flat = false;

  FitProblem Problem() {
    FitProblem p;
    p.groups.push_back({"wplus", {x}, {Phase::kWPlus}});
    p.groups.push_back({"noise", {y}, {Phase::kNoise}});
    p.alternates = true;
    p.evaluate = [this](Phase phase) {
      torch::Tensor l;
      if (phase == Phase::kNoise)
        l = noise_level + 0 * y.sum(1);
      else
        l = 1.0 + (wplus_flat ? 0 * x : x.pow(2)).sum(1);
      return LossTerms{l, torch::zeros_like(l), l};
    };
    return p;
  }
};

FitSettings Adaptive(int max_steps) {
  FitSettings s;
  s.stage = "optimise";
  s.start = "mean";
  s.iterations = max_steps;
  s.adaptive = true;
  s.min_iterations = 60;
  s.window = 50;  // not a multiple of the 20-step W+/noise cycle
  s.rel_tolerance = 1e-3;
  s.lr = 0.05;
  s.phase_steps = 10;
  return s;
}

TEST(FitLoop, AdaptiveStoppingDoesNotStopWhileOnePhaseStillImproves) {
  TwoPhases tp;
  auto problem = tp.Problem();
  FitContext ctx;
  auto out = RunFit(problem, Adaptive(300), ctx);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  // Totals 50 steps apart compare a W+ step with a noise step: the flat
  // noise level would have stopped this run at the first test (step 60).
  EXPECT_EQ(out->iterations, 300);
  EXPECT_LT(tp.x.item<double>(), 4.0);
}

TEST(FitLoop, AdaptiveStoppingStopsWhenEveryPhaseHasStalled) {
  TwoPhases tp;
  tp.wplus_flat = true;
  tp.noise_level = 3.0;  // flat too, at another level
  auto problem = tp.Problem();
  FitContext ctx;
  auto out = RunFit(problem, Adaptive(1000), ctx);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  EXPECT_GE(out->iterations, 60);
  EXPECT_LE(out->iterations, 120);
}

}  // namespace
}  // namespace mg
