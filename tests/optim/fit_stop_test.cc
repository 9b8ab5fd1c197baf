#include "core/engine/optim/fit_stop.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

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
      return LossTerms{l, torch::zeros_like(l), l, {}};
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

TEST(ValidationStop, WaitsAFractionOfTheStepsToTheLastRealGain) {
  ValidationStop v(/*rel_tolerance=*/0.01, /*patience=*/0.25,
                   /*min_patience=*/5);
  for (int i = 1; i <= 40; ++i) v.Add(i, 1.0 / i);  // gains of > 1 % a step
  EXPECT_FALSE(v.Converged(40));
  // From step 41 on, gains under 1 % of the score at the last real gain:
  // they are kept as better iterates but do not restart the wait.
  double score = 1.0 / 40;
  for (int i = 41; i <= 49; ++i) {
    score *= 0.999;
    EXPECT_TRUE(v.Add(i, score)) << i;  // still the best so far
    EXPECT_FALSE(v.Converged(i)) << i;
  }
  EXPECT_TRUE(v.Add(50, score * 0.999));
  EXPECT_TRUE(v.Converged(50));  // 40 + ceil(0.25 x 40)
}

TEST(ValidationStop, ARiseIsNoGainAndShortRunsWaitTheLeastPatience) {
  ValidationStop v(0.01, 0.25, 5);
  EXPECT_FALSE(v.Converged(100));  // nothing scored yet
  EXPECT_TRUE(v.Add(1, 1.0));
  EXPECT_TRUE(v.Add(2, 0.5));
  EXPECT_FALSE(v.Add(3, 0.8));
  EXPECT_FALSE(v.Add(4, std::nan("")));
  EXPECT_FALSE(v.Converged(6));
  EXPECT_TRUE(v.Converged(7));  // 2 + max(5, ceil(0.5))
}

TEST(ValidationStop, ARestartWaitsFromItsStepWithItsOwnLeastPatience) {
  ValidationStop v(0.01, 0.25, 30);
  for (int i = 1; i <= 40; ++i) v.Add(i, 1.0 / i);
  EXPECT_FALSE(v.Converged(69));
  EXPECT_TRUE(v.Converged(70));  // 40 + max(30, ceil(0.25 x 40))
  v.Restart(70, 5);
  EXPECT_FALSE(v.Converged(74));
  EXPECT_TRUE(v.Converged(75));  // 70 + max(5, 0)
  // A gain is measured from the best so far, not from the restart's score.
  EXPECT_TRUE(v.Add(76, 0.995 / 40));
  EXPECT_TRUE(v.Converged(76));
  EXPECT_TRUE(v.Add(77, 0.98 / 40));  // a real gain: waits again
  EXPECT_FALSE(v.Converged(81));
  EXPECT_TRUE(v.Converged(82));  // 77 + max(5, ceil(0.25 x (77 - 70)))
}

// Training loss x^2 falls all the way to 0; the validation score |x - 3|
// is lowest at x = 3, which the fit passes on its way down from 10.
struct OverfitsPastThree {
  torch::Tensor x = torch::full({1, 1}, 10.0).set_requires_grad(true);
  std::map<double, double> x_at_score;  // validation score -> x scored

  FitProblem Problem() {
    FitProblem p;
    p.groups.push_back({"x", {x}, {Phase::kPixels}});
    p.single_phase = Phase::kPixels;
    p.evaluate = [this](Phase) {
      auto l = x.pow(2).sum(1);
      LossTerms t{l, torch::zeros_like(l), l, {}};
      t.validation = (x.detach() - 3).abs().sum(1);
      x_at_score[t.validation.item<double>()] = x.item<double>();
      return t;
    };
    return p;
  }
};

FitSettings OnValidation(int read_every) {
  FitSettings s;
  s.stage = "optimise";
  s.start = "mean";
  s.iterations = 2000;
  s.adaptive = true;
  s.stop_on_validation = true;
  s.min_iterations = 10;
  s.window = 10;
  s.rel_tolerance = 1e-3;
  s.patience = 0.25;
  s.lr = 0.05;
  s.read_every = read_every;
  return s;
}

TEST(FitLoop, StopsOnTheValidationScoreAndReturnsItsBestIterate) {
  for (int read_every : {1, 4}) {
    OverfitsPastThree p;
    auto problem = p.Problem();
    FitContext ctx;
    auto out = RunFit(problem, OnValidation(read_every), ctx);
    ASSERT_TRUE(out.ok()) << out.status().ToString();
    // Lr 0.05 from 10 passes 3 after about 140 steps; the training loss
    // alone would run all 2000.
    EXPECT_LT(out->iterations, 400) << read_every;
    ASSERT_GT(out->best_iteration, 0);
    EXPECT_LT(out->best_iteration, out->iterations);
    // The returned variables are exactly those of the best score.
    const double best = p.x_at_score.begin()->first;
    EXPECT_LT(best, 0.06);
    EXPECT_DOUBLE_EQ(p.x.item<double>(), p.x_at_score.begin()->second)
        << read_every;
    EXPECT_NEAR(out->total[0], std::pow(p.x.item<double>(), 2), 1e-5);  // float
  }
}

// Training and validation loss |x - 3| under public mode's Adam, whose every
// step is lr long: at one rate x hops around 3 and the score stalls near
// lr; only a smaller rate gets closer.
struct HopsAroundThree {
  torch::Tensor x = torch::full({1, 1}, 10.13).set_requires_grad(true);
  std::vector<double> distances;  // |x - 3| at each evaluation

  FitProblem Problem() {
    FitProblem p;
    p.groups.push_back({"x", {x}, {Phase::kPixels}});
    p.single_phase = Phase::kPixels;
    p.evaluate = [this](Phase) {
      auto l = (x - 3).abs().sum(1);
      distances.push_back(l.item<double>());
      return LossTerms{l, torch::zeros_like(l), l, l.detach()};
    };
    return p;
  }
};

struct HalvingRun {
  double distance;  // |x - 3| returned
  int steps, best_iteration;
  double last_hops;  // the largest |x - 3| of the last 10 steps
};

HalvingRun RunHopsAroundThree(int halvings, bool last_after_halvings) {
  HopsAroundThree p;
  auto problem = p.Problem();
  FitContext ctx;
  FitSettings s = OnValidation(1);
  s.lr = 0.5;
  s.optimizer = OptimizerMode::kPublicFreshAdam;
  s.rel_tolerance = 0.01;
  s.plateau_halvings = halvings;
  s.halving_patience = 10;
  s.last_after_halvings = last_after_halvings;
  auto out = RunFit(problem, s, ctx);
  EXPECT_TRUE(out.ok()) << out.status().ToString();
  if (!out.ok()) return {};
  return {std::abs(p.x.item<double>() - 3), out->iterations,
          out->best_iteration,
          *std::max_element(p.distances.end() - 11, p.distances.end() - 1)};
}

TEST(FitLoop, HalvesTheRateFromItsBestIterateOnAPlateau) {
  const HalvingRun fixed = RunHopsAroundThree(0, false);
  const HalvingRun halved = RunHopsAroundThree(4, false);
  EXPECT_GT(fixed.distance, 0.01);
  // Four halvings: steps of lr / 16, each from the best point so far.
  EXPECT_LT(halved.distance, 0.25 * fixed.distance);
  EXPECT_GT(fixed.last_hops, 0.2);  // up to lr = 0.5
  EXPECT_LT(halved.last_hops, 0.07);  // up to lr / 16
  EXPECT_GT(halved.steps, fixed.steps);
  EXPECT_LT(halved.steps, 2000);  // it still stops
  EXPECT_GT(halved.best_iteration, 0);
}

TEST(FitLoop, AfterAHalvingItCanEndAtItsLastIterate) {
  const HalvingRun best = RunHopsAroundThree(1, false);
  const HalvingRun last = RunHopsAroundThree(1, true);
  EXPECT_EQ(last.steps, best.steps);  // the same run, another ending
  EXPECT_GT(best.best_iteration, 0);
  EXPECT_EQ(last.best_iteration, 0);
  EXPECT_NE(last.distance, best.distance);
  // Without a halving the flag changes nothing: the best iterate it is.
  EXPECT_GT(RunHopsAroundThree(0, true).best_iteration, 0);
}

TEST(FitLoop, WithoutTheValidationRuleTheSameFitRunsOnItsLoss) {
  OverfitsPastThree p;
  auto problem = p.Problem();
  FitContext ctx;
  FitSettings s = OnValidation(1);
  s.stop_on_validation = false;
  s.iterations = 600;
  auto out = RunFit(problem, s, ctx);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  EXPECT_EQ(out->best_iteration, 0);
  EXPECT_LT(std::abs(p.x.item<double>()), 1.0);  // past 3, towards 0
}

}  // namespace
}  // namespace mg
