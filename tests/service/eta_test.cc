// The server's ETA (server/jobs/eta.h): a configuration it has not run is
// timed from its reconstruction plan's work (core/engine/optim/plan.h) at the
// step times it learned; one it has run, from the run's profile, scaled by
// the pace the current run keeps against it.
#include "server/jobs/eta.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "server/jobs/eta_calibration.h"
#include "server/jobs/job_options.h"
#include "tests/service/harness.h"

namespace mg::server {
namespace {

constexpr int kPhotos = 7;

// The plan's work in units for `o` on `photo_side` photos, as BuildPlan
// gives it to the engine's ETA, the summary and mgrecon --dry-run.
double PlanUnits(const pb::JobOptions& o, int photo_side,
                 const Model* model = nullptr) {
  PlanFacts facts;
  facts.photos = kPhotos;
  facts.photo_resolution = photo_side;
  if (model) {
    facts.has_generator = true;
    facts.generator_resolution = model->generator->architecture().resolution;
    facts.has_vgg = model->vgg != nullptr;
    facts.has_specular_files = model->has_specular_start();
  }
  auto plan = BuildPlan(ToReconstructOptions(o), facts);
  EXPECT_TRUE(plan.ok()) << plan.status().ToString();
  double units = 0;
  if (plan.ok())
    for (const StageWork& w : PlanWork(*plan)) units += w.units;
  return units;
}

struct Case {
  const char* what;
  pb::JobOptions options;
  int photo_side;
};

// Every case's estimate above the first one's, per plan unit above it: one
// rate for all, the learned seconds per unit.
void ExpectProportionalToPlanWork(const EtaEstimator& eta,
                                  const std::vector<Case>& cases,
                                  double unit_seconds,
                                  const Model* model = nullptr) {
  const Case& base = cases.front();
  const double e0 =
      eta.EstimateJobSeconds(base.options, {kPhotos, base.photo_side});
  const double w0 = PlanUnits(base.options, base.photo_side, model);
  for (size_t i = 1; i < cases.size(); ++i) {
    const Case& c = cases[i];
    const double e = eta.EstimateJobSeconds(c.options, {kPhotos, c.photo_side});
    const double w = PlanUnits(c.options, c.photo_side, model);
    ASSERT_GT(w, w0) << c.what;
    EXPECT_NEAR((e - e0) / (w - w0), unit_seconds, 1e-9 * unit_seconds)
        << c.what << ": " << e << " s for " << w << " units against " << e0
        << " s for " << w0;
  }
}

pb::JobOptions PerPixelJob(int iterations, std::vector<int> refine) {
  pb::JobOptions o;
  o.set_method(pb::PERPIXEL);
  o.set_iterations(iterations);
  for (int r : refine) o.add_refine_resolutions(r);
  return o;
}

TEST(Eta, UnseenPerPixelJobsAreTimedByTheirPlansWork) {
  EtaEstimator eta;
  const double step = 0.05;  // a learned 256^2 per-pixel step
  eta.ObserveStep(pb::PERPIXEL, 256, step);
  // The per-pixel working size is 256^2: a plan unit is one such step.
  ExpectProportionalToPlanWork(
      eta,
      {{"100 steps, no refinement", PerPixelJob(100, {0}), 512},
       {"300 steps", PerPixelJob(300, {0}), 512},
       {"refined to 512 and 1024", PerPixelJob(100, {512, 1024}), 512},
       // No refinement asked: the default refines up to the photos' size.
       {"default refinement of 512^2 photos", PerPixelJob(100, {}), 512}},
      step);
  // Photos at the working size need no refinement.
  EXPECT_LT(eta.EstimateJobSeconds(PerPixelJob(100, {}), {kPhotos, 256}),
            eta.EstimateJobSeconds(PerPixelJob(100, {}), {kPhotos, 512}));
}

// A fresh server's estimates are this machine's: the start-up calibration
// (server/jobs/eta_calibration.h) times per-pixel steps and the estimator
// prices every plan unit at that step, not at the CPU prior.
TEST(Eta, StartUpCalibrationPricesPlansAtThisMachinesStep) {
  EtaEstimator eta;
  const StatusOr<StepCalibration> timed = CalibrateStepTimes(nullptr, &eta);
  ASSERT_TRUE(timed.ok()) << timed.status().ToString();
  EXPECT_GT(timed->perpixel_step_s, 0);
  EXPECT_LT(timed->materialgan_step_s, 0) << "no model, no latent steps";
  ExpectProportionalToPlanWork(
      eta,
      {{"100 steps", PerPixelJob(100, {0}), 512},
       {"300 steps", PerPixelJob(300, {0}), 512},
       {"refined to 512", PerPixelJob(100, {512}), 512}},
      timed->perpixel_step_s);
}

TEST(Eta, UnseenMaterialGanJobsCountTheStartsTheirPlanRuns) {
  namespace fs = std::filesystem;
  const std::string root = testing::MakeTempDir("mg-eta-plan-");
  ASSERT_TRUE(testing::MakeTinyModel(root + "/model", 5))
      << "see " << root << "/model.log";
  StatusOr<Model> model = LoadModel(root + "/model");
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  EtaEstimator eta(&*model);
  const int side = model->generator->architecture().resolution;
  const double step = 0.3;  // a learned step of one start
  eta.ObserveStep(pb::MATERIALGAN, side, step);
  auto job = [](pb::InitMode init, int iterations) {
    pb::JobOptions o;
    o.set_method(pb::MATERIALGAN);
    o.set_init(init);
    o.set_iterations(iterations);
    o.add_refine_resolutions(0);
    return o;
  };
  // Adaptive runs trials of two starts and then one; paper fits both.
  ExpectProportionalToPlanWork(
      eta,
      {{"mean, 40 steps", job(pb::MEAN, 40), side},
       {"mean, 80 steps", job(pb::MEAN, 80), side},
       {"adaptive, 40 steps", job(pb::ADAPTIVE, 40), side},
       {"paper, 40 steps", job(pb::PAPER, 40), side}},
      step, &*model);
  mg::testing::RemoveTree(root);
}

// A profile: 1 s decode, 8 s of 100 optimiser steps, 1 s write.
RunProfile Profile() {
  return {{"", "", 0, 0, 0.0},
          {"decode", "", 0, 0, 1.0},
          {"optimise", "const", 256, 100, 8.0},
          {"write", "", 0, 0, 1.0}};
}

// At step `iteration` of the optimise stage of a run that took `pace` times
// the profile's time so far.
RunPosition InOptimise(int iteration, double pace) {
  const RunProfile p = Profile();
  RunPosition at;
  at.index = 2;
  at.stage = p[2];
  at.stage.seconds = pace * p[2].seconds * iteration / p[2].steps;
  at.iteration = iteration;
  at.budget = p[2].steps;
  at.before = pace * (p[0].seconds + p[1].seconds);
  return at;
}

TEST(Eta, ARunIsTimedByItsProfileAtItsOwnPace) {
  EtaEstimator eta;
  const pb::JobOptions options = PerPixelJob(100, {0});
  const RunProfile profile = Profile();
  eta.ObserveRun(options, profile);
  double total = 0;
  for (const StageTiming& s : profile) total += s.seconds;
  EXPECT_DOUBLE_EQ(eta.EstimateJobSeconds(options), total);

  // What the profile has left after step i of optimise.
  auto left = [&](int i) {
    return profile[2].seconds * (100 - i) / 100 + profile[3].seconds;
  };
  // On the profile's pace: the profile's remainder.
  EXPECT_NEAR(*eta.EstimateRemaining(options, InOptimise(50, 1.0)), left(50),
              1e-9);
  // Twice as slow (a loaded machine) or twice as fast: the estimate follows,
  // the more the further the run has come.
  for (double pace : {2.0, 0.5}) {
    double previous = 1.0;
    for (int i : {10, 50, 90}) {
      const double ratio =
          *eta.EstimateRemaining(options, InOptimise(i, pace)) / left(i);
      EXPECT_GT(std::abs(ratio - 1), std::abs(previous - 1))
          << "pace " << pace << " at step " << i;
      EXPECT_LT(std::abs(ratio - 1), std::abs(pace - 1)) << pace;
      previous = ratio;
    }
    // With most of the profile run, nearer the run's pace than the
    // profile's.
    const double late =
        *eta.EstimateRemaining(options, InOptimise(90, pace)) / left(90);
    EXPECT_LT(std::abs(late - pace), std::abs(late - 1)) << pace;
  }
}

// A configuration's first run in a process is cold: the second replaces
// its profile, later ones blend in.
TEST(Eta, TheSecondRunReplacesTheColdFirst) {
  EtaEstimator eta;
  const pb::JobOptions options = PerPixelJob(100, {0});
  auto scaled = [](double factor) {
    RunProfile p = Profile();
    for (StageTiming& s : p) s.seconds *= factor;
    return p;
  };
  const double total = eta.EstimateJobSeconds(options, {kPhotos, 512});
  eta.ObserveRun(options, scaled(3.0));
  const double cold = eta.EstimateJobSeconds(options);
  EXPECT_NE(cold, total);  // the profile, not the plan
  eta.ObserveRun(options, scaled(1.0));
  const double warm = eta.EstimateJobSeconds(options);
  EXPECT_DOUBLE_EQ(warm, cold / 3);
  eta.ObserveRun(options, scaled(1.5));
  const double third = eta.EstimateJobSeconds(options);
  EXPECT_GT(third, warm);
  EXPECT_LT(third, 1.5 * warm);
}

}  // namespace
}  // namespace mg::server
