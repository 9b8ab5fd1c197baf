#include "core/engine/optim/fit_loop.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>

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
      return LossTerms{l, torch::zeros_like(l), l};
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

TEST(FitLoop, ConvergesOnABowl) {
  Bowl bowl;
  auto problem = bowl.Problem();
  FitContext ctx;
  auto out = RunFit(problem, Settings(300), ctx);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  EXPECT_EQ(out->iterations, 300);
  EXPECT_LT(out->total[0], 1e-3);
}

TEST(FitLoop, SurvivesInjectedNanByRollingBackAndHalvingLr) {
  Bowl bowl;
  bowl.poison = [](int call) { return call == 5 || call == 6; };
  auto problem = bowl.Problem();
  FitContext ctx;
  auto out = RunFit(problem, Settings(300), ctx);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  EXPECT_EQ(ctx.nonfinite_events, 2);
  EXPECT_EQ(out->iterations, 300);  // bad steps are retried, not counted
  EXPECT_TRUE(std::isfinite(out->total[0]));
  EXPECT_LT(out->total[0], 1e-2);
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

TEST(FitLoop, ResumesFromItsCheckpoint) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("mg_fit_ckpt_" + std::to_string(::getpid()) + ".pt");
  std::filesystem::remove(path);
  // Uninterrupted reference run.
  Bowl ref;
  auto ref_problem = ref.Problem();
  FitContext ref_ctx;
  ASSERT_TRUE(RunFit(ref_problem, Settings(40), ref_ctx).ok());

  // Interrupted at 25 (checkpoint at 20), then resumed.
  Bowl first;
  auto p1 = first.Problem();
  CancelToken token;
  CancelAt sink(&token, 25);
  FitContext c1;
  c1.cancel = &token;
  c1.progress = &sink;
  auto s = Settings(40);
  s.checkpoint_path = path.string();
  s.checkpoint_every = 10;
  ASSERT_FALSE(RunFit(p1, s, c1).ok());

  Bowl second;
  auto p2 = second.Problem();
  FitContext c2;
  auto out = RunFit(p2, s, c2);
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(second.calls, 20 + 1);  // steps 21..40, then a final evaluation
  EXPECT_TRUE(torch::allclose(second.x, ref.x, 1e-6, 1e-7));
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace mg
