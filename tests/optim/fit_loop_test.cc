#include "core/engine/optim/fit_loop.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include "core/engine/device.h"

namespace mg {
namespace {

// A quadratic bowl: loss = mean((x - target)^2) per batch row.
struct Bowl {
  torch::Tensor x = torch::zeros({1, 4}).set_requires_grad(true);
  torch::Tensor target = torch::tensor({{1.0f, -2.0f, 0.5f, 3.0f}});
  int calls = 0;
  std::function<bool(int)> poison = [](int) { return false; };

  FitProblem Problem() {
    FitProblem p;
    p.groups.push_back({"x", {x}, {Phase::kPixels}});
    p.single_phase = Phase::kPixels;
    p.evaluate = [this](Phase) {
      auto l = (x - target).pow(2).mean(1);
      if (poison(calls++)) l = l * std::nan("");
      return LossTerms{l, torch::zeros_like(l), l, {}};
    };
    return p;
  }
};

FitSettings Settings(int iterations) {
  FitSettings s;
  s.stage = "test";
  s.start = "zero";
  s.iterations = iterations;
  s.lr = 0.1;
  return s;
}

TEST(PhaseSchedule, AlternatesKStepsStartingWithWPlus) {
  for (int i = 0; i < 10; ++i)
    EXPECT_EQ(PhaseAt(PhaseSchedule::kAlternate, 10, i, 1000), Phase::kWPlus);
  for (int i = 10; i < 20; ++i)
    EXPECT_EQ(PhaseAt(PhaseSchedule::kAlternate, 10, i, 1000), Phase::kNoise);
  EXPECT_EQ(PhaseAt(PhaseSchedule::kAlternate, 10, 20, 1000), Phase::kWPlus);
  EXPECT_EQ(PhaseAt(PhaseSchedule::kSequential, 10, 499, 1000), Phase::kWPlus);
  EXPECT_EQ(PhaseAt(PhaseSchedule::kSequential, 10, 500, 1000), Phase::kNoise);
  EXPECT_EQ(PhaseAt(PhaseSchedule::kJoint, 10, 15, 1000), Phase::kJoint);
}

TEST(LrFactor, WarmsUpLinearlyAndDecaysByACosineToTheFinalFraction) {
  FitSettings s = Settings(101);
  EXPECT_DOUBLE_EQ(LrFactor(s, 0), 1);  // constant by default
  EXPECT_DOUBLE_EQ(LrFactor(s, 100), 1);
  s.lr_decay = LrDecay::kCosine;
  s.lr_final = 0.1;
  EXPECT_DOUBLE_EQ(LrFactor(s, 0), 1);
  EXPECT_NEAR(LrFactor(s, 50), 0.55, 1e-12);  // halfway: the mean
  EXPECT_NEAR(LrFactor(s, 100), 0.1, 1e-12);
  EXPECT_NEAR(LrFactor(s, 500), 0.1, 1e-12);  // past the plan: the floor
  s.warmup_steps = 4;
  EXPECT_NEAR(LrFactor(s, 0), 0.25, 1e-12);
  EXPECT_NEAR(LrFactor(s, 3),
              1.0 * (0.1 + 0.9 * 0.5 * (1 + std::cos(M_PI * 0.03))), 1e-12);
}

TEST(FitLoop, ConvergesOnABowl) {
  Bowl bowl;
  auto problem = bowl.Problem();
  FitContext ctx;
  auto out = RunFit(problem, Settings(300), ctx);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  EXPECT_EQ(out->iterations, 300);
  EXPECT_LT(out->total[0], 1e-3);
}

// Records the variables after every step (events without a message) and
// after each non-finite step's rollback (the event that says so).
struct Trace : ProgressSink {
  explicit Trace(std::vector<torch::Tensor> watched) : watched(watched) {}
  void OnProgress(const ProgressEvent& e) override {
    std::vector<torch::Tensor> now;
    for (const auto& t : watched) now.push_back(t.detach().clone());
    if (e.message.empty()) {
      steps.push_back(now);
    } else if (e.message.find("non-finite") != std::string::npos) {
      rollbacks.push_back(now);
      rollback_at.push_back(steps.size());
    }
  }
  std::vector<torch::Tensor> watched;
  std::vector<std::vector<torch::Tensor>> steps, rollbacks;
  std::vector<size_t> rollback_at;  // steps seen before each rollback
};

// Fresh Adam moves every coordinate by exactly lr per step while the bowl's
// far target keeps the gradient's sign, so step sizes read off the trace.
TEST(FitLoop, SurvivesInjectedNanByRollingBackAndHalvingLr) {
  Bowl bowl;
  bowl.target = torch::full({1, 4}, 100.0f);
  auto problem = bowl.Problem();
  Trace trace({bowl.x});
  FitContext ctx;
  ctx.progress = &trace;
  ctx.inject_nan_at = {5};  // the loss of the 6th step is NaN
  auto s = Settings(12);
  s.optimizer = OptimizerMode::kPublicFreshAdam;
  auto out = RunFit(problem, s, ctx);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  EXPECT_EQ(ctx.nonfinite_events, 1);
  EXPECT_EQ(out->iterations, 12);  // the bad step is retried, not counted
  ASSERT_EQ(trace.rollback_at.size(), 1u);
  const size_t k = trace.rollback_at[0];
  ASSERT_EQ(k, 5u);
  ASSERT_GE(trace.steps.size(), k + 2);
  // Rolled back: not left at the variables whose loss was NaN, but put
  // back to an earlier good state (the one before the step that led there).
  const auto& restored = trace.rollbacks[0][0];
  EXPECT_FALSE(torch::equal(restored, trace.steps[k - 1][0]))
      << "the NaN step was skipped, not rolled back";
  EXPECT_TRUE(torch::allclose(restored, trace.steps[k - 2][0]))
      << restored << " vs " << trace.steps[k - 2][0];
  // Every step before moved lr; every step after the rollback moves lr/2.
  auto move = [&](const torch::Tensor& a, const torch::Tensor& b) {
    return (a - b).abs().max().item<double>();
  };
  EXPECT_NEAR(move(trace.steps[1][0], trace.steps[0][0]), 0.1, 1e-5);
  EXPECT_NEAR(move(trace.steps[k][0], restored), 0.05, 1e-5);
  EXPECT_NEAR(move(trace.steps[k + 1][0], trace.steps[k][0]), 0.05, 1e-5);
  EXPECT_TRUE(torch::isfinite(bowl.x).all().item<bool>());
}

// Reads every 4 steps: one device-to-host copy per read (and one for the
// final evaluation) instead of one per step, and, with nothing non-finite
// and no stop test, the very steps of the stepwise run.
TEST(FitLoop, DeferredReadsCopyOncePerReadAndTakeTheSameSteps) {
  std::vector<torch::Tensor> finals;
  for (int read_every : {1, 4}) {
    Bowl bowl;
    auto problem = bowl.Problem();
    Trace trace({bowl.x});
    FitContext ctx;
    ctx.progress = &trace;
    auto s = Settings(12);
    s.read_every = read_every;
    const int64_t reads_before = HostReadCount();
    auto out = RunFit(problem, s, ctx);
    ASSERT_TRUE(out.ok()) << out.status().ToString();
    EXPECT_EQ(HostReadCount() - reads_before, 12 / read_every + 1);
    EXPECT_EQ(trace.steps.size(), 12u);  // every step still reported
    EXPECT_EQ(out->iterations, 12);
    finals.push_back(bowl.x.detach().clone());
  }
  EXPECT_TRUE(torch::equal(finals[0], finals[1]));
}

// Fresh Adam moves each coordinate by exactly lr towards the far target, so
// the final value counts the steps kept: a NaN at the 6th step rolls back
// to the state before the last step read finite, at half the rate.
TEST(FitLoop, DeferredReadsRollANonFiniteStepBackToTheLastRead) {
  for (int read_every : {1, 4}) {
    Bowl bowl;
    bowl.target = torch::full({1, 4}, 100.0f);
    auto problem = bowl.Problem();
    FitContext ctx;
    ctx.inject_nan_at = {5};
    auto s = Settings(12);
    s.optimizer = OptimizerMode::kPublicFreshAdam;
    s.read_every = read_every;
    auto out = RunFit(problem, s, ctx);
    ASSERT_TRUE(out.ok()) << out.status().ToString();
    EXPECT_EQ(ctx.nonfinite_events, 1);
    EXPECT_EQ(out->iterations, 12);
    // Stepwise: back to 4 steps (0.4), then 7 of 0.05. Every 4: the read
    // after step 4 holds the state before it (0.3), then 8 of 0.05.
    const double expected = read_every == 1 ? 0.75 : 0.7;
    EXPECT_NEAR(bowl.x.max().item<double>(), expected, 1e-5) << read_every;
    EXPECT_NEAR(bowl.x.min().item<double>(), expected, 1e-5) << read_every;
  }
}

TEST(FitLoop, NanOnTwoCallsInARowStillConverges) {
  Bowl bowl;
  bowl.poison = [](int call) { return call == 5 || call == 6; };
  auto problem = bowl.Problem();
  FitContext ctx;
  auto out = RunFit(problem, Settings(300), ctx);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  EXPECT_EQ(ctx.nonfinite_events, 2);
  EXPECT_EQ(out->iterations, 300);
  EXPECT_LT(out->total[0], 1e-2);
}

// Two groups, one per phase; the loss depends on both, so each has a
// gradient in every phase and only the schedule keeps one still.
TEST(FitLoop, TheGroupAPhaseDoesNotStepStaysBitIdentical) {
  auto a = torch::zeros({1, 3}).set_requires_grad(true);
  auto b = torch::zeros({1, 2}).set_requires_grad(true);
  FitProblem p;
  p.groups.push_back({"wplus", {a}, {Phase::kWPlus}});
  p.groups.push_back({"noise", {b}, {Phase::kNoise}});
  p.alternates = true;
  std::vector<Phase> phases;
  p.evaluate = [&](Phase phase) {
    phases.push_back(phase);
    auto l = (a - 1).pow(2).sum(1) + (b + 2).pow(2).sum(1);
    return LossTerms{l, torch::zeros_like(l), l, {}};
  };
  Trace trace({a, b});
  FitContext ctx;
  ctx.progress = &trace;
  auto s = Settings(12);
  s.phase_steps = 3;
  ASSERT_TRUE(RunFit(p, s, ctx).ok());
  ASSERT_EQ(trace.steps.size(), 12u);
  std::vector<torch::Tensor> before = {torch::zeros({1, 3}),
                                       torch::zeros({1, 2})};
  for (int i = 0; i < 12; ++i) {
    const bool wplus = (i / 3) % 2 == 0;
    EXPECT_EQ(phases[i], wplus ? Phase::kWPlus : Phase::kNoise) << i;
    const auto& now = trace.steps[i];
    const int still = wplus ? 1 : 0, moving = 1 - still;
    EXPECT_TRUE(torch::equal(now[still], before[still]))
        << "step " << i << " moved the " << p.groups[still].name << " group";
    EXPECT_FALSE(torch::equal(now[moving], before[moving])) << "step " << i;
    before = now;
  }
}

TEST(FitLoop, PersistentNanFailsWithAClearReason) {
  Bowl bowl;
  bowl.poison = [](int call) { return call >= 3; };
  auto problem = bowl.Problem();
  FitContext ctx;
  auto s = Settings(100);
  s.max_nonfinite_retries = 4;
  auto out = RunFit(problem, s, ctx);
  ASSERT_FALSE(out.ok());
  EXPECT_EQ(out.status().code(), StatusCode::kAborted);
  EXPECT_NE(out.status().message().find("non-finite"), std::string::npos);
  EXPECT_EQ(ctx.nonfinite_events, 5);
  EXPECT_TRUE(torch::isfinite(bowl.x).all().item<bool>());
}

TEST(FitLoop, AdaptiveStopsWhenTheLossPlateaus) {
  Bowl bowl;
  auto problem = bowl.Problem();
  FitContext ctx;
  auto s = Settings(5000);
  s.adaptive = true;
  s.min_iterations = 20;
  s.window = 20;
  s.rel_tolerance = 1e-3;
  auto out = RunFit(problem, s, ctx);
  ASSERT_TRUE(out.ok());
  EXPECT_LT(out->iterations, 5000);
  EXPECT_GE(out->iterations, 20);
}

class CancelAt : public ProgressSink {
 public:
  CancelAt(CancelToken* token, int at) : token_(token), at_(at) {}
  void OnProgress(const ProgressEvent& e) override {
    last = e.iteration;
    if (e.iteration == at_) token_->Cancel();
  }
  int last = 0;

 private:
  CancelToken* token_;
  int at_;
};

TEST(FitLoop, CancellationStopsBeforeTheNextStep) {
  Bowl bowl;
  auto problem = bowl.Problem();
  CancelToken token;
  CancelAt sink(&token, 7);
  FitContext ctx;
  ctx.cancel = &token;
  ctx.progress = &sink;
  auto out = RunFit(problem, Settings(100), ctx);
  ASSERT_FALSE(out.ok());
  EXPECT_EQ(out.status().code(), StatusCode::kCancelled);
  EXPECT_EQ(sink.last, 7);
  EXPECT_EQ(bowl.calls, 7);
}

// Cancels at `at`; step `slow` takes seconds (a 1024^2 refinement step).
class SlowStepThenCancel : public CancelAt {
 public:
  SlowStepThenCancel(CancelToken* token, int slow, int at)
      : CancelAt(token, at), slow_(slow) {}
  void OnProgress(const ProgressEvent& e) override {
    if (e.iteration == slow_)
      std::this_thread::sleep_for(std::chrono::milliseconds(5200));
    CancelAt::OnProgress(e);
  }

 private:
  int slow_;
};

struct Resumed {
  int calls = 0;  // loss evaluations of the resumed run
  torch::Tensor x;
};

// Runs 40 steps of `s` with a checkpoint file until `sink` cancels `token`,
// then again in a fresh problem, which resumes from the checkpoint.
Resumed InterruptThenResume(FitSettings s, CancelAt* sink, CancelToken* token) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("mg_fit_ckpt_" + std::to_string(::getpid()) + ".pt");
  std::filesystem::remove(path);
  s.checkpoint_path = path.string();
  Bowl first;
  auto p1 = first.Problem();
  FitContext c1;
  c1.cancel = token;
  c1.progress = sink;
  EXPECT_FALSE(RunFit(p1, s, c1).ok());
  Bowl second;
  auto p2 = second.Problem();
  FitContext c2;
  EXPECT_TRUE(RunFit(p2, s, c2).ok());
  std::filesystem::remove(path);
  return {second.calls, second.x};
}

TEST(FitLoop, ResumesFromItsCheckpoint) {
  Bowl ref;  // uninterrupted
  auto ref_problem = ref.Problem();
  FitContext ref_ctx;
  ASSERT_TRUE(RunFit(ref_problem, Settings(40), ref_ctx).ok());
  // Interrupted at 25 (checkpoint at 20), then resumed.
  CancelToken token;
  CancelAt sink(&token, 25);
  auto s = Settings(40);
  s.checkpoint_every = 10;
  const Resumed second = InterruptThenResume(s, &sink, &token);
  EXPECT_EQ(second.calls, 20 + 1);  // steps 21..40, then a final evaluation
  EXPECT_TRUE(torch::allclose(second.x, ref.x, 1e-6, 1e-7));
}

TEST(FitLoop, SlowStepsAreCheckpointedByTimeAsWell) {
  CancelToken token;
  SlowStepThenCancel sink(&token, 3, 5);
  auto s = Settings(40);
  s.checkpoint_every = 1000;  // never by count in this run
  // Saved after the slow step 3 (over 5 s since the start): steps 4..40.
  EXPECT_EQ(InterruptThenResume(s, &sink, &token).calls, 37 + 1);
}

}  // namespace
}  // namespace mg
