// Start selection through Reconstruct, on scenes where one start clearly
// wins: the scene is (close to) the generator's output for that start. The
// specular start is the model's latent_const files, set here to a latent far
// from the mean.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <chrono>
#include <map>
#include <string>

#include "core/engine/optim/reconstruct.h"
#include "core/engine/optim/starts.h"
#include "core/engine/vgg19_features.h"
#include "tests/optim/test_scene.h"
#include "tests/optim/tiny_model.h"

namespace mg {
namespace {

using testing::FarLatent;
using testing::MapsOf;
using testing::RenderedCapture;
using testing::TinyModel;

constexpr int kTrial = 8, kMain = 6;

struct Scene {
  Model model;
  LatentStart mean, specular;
};

// Glossy outputs (low roughness, bright specular) make every scene show
// the flash highlight, so the adaptive mode races both starts.
Scene GlossyScene() {
  Scene s{TinyModel(21, /*roughness=*/-0.8, /*specular=*/0.6), {}, {}};
  s.specular = FarLatent(s.model, 5);
  s.model.latent_const_w = s.specular.wplus;
  s.model.latent_const_noise = s.specular.noise;
  s.mean = MeanStart(s.model);
  return s;
}

// Photos of a latent a fifth of the way from `from` towards `to`'s
// neighbour: `from` is closest by far, yet has something left to fit.
Capture NearCapture(const Model& model, const LatentStart& near,
                    const LatentStart& other) {
  LatentStart t = near;
  t.wplus = 0.85 * near.wplus + 0.15 * other.wplus;
  for (auto& n : t.noise) n = 0.8 * n;
  return RenderedCapture(MapsOf(model, t), 5);
}

ReconstructOptions Options(InitMode init) {
  ReconstructOptions o;
  o.method = Method::kMaterialGan;
  o.init = init;
  o.iterations = kMain;
  o.trial_iterations = kTrial;
  return o;
}

// history records of `stage` for `start`, in order.
std::vector<LossRecord> Records(const ReconstructResult& r,
                                const std::string& stage,
                                const std::string& start) {
  std::vector<LossRecord> out;
  for (const auto& h : r.history)
    if (h.stage == stage && h.start == start) out.push_back(h);
  return out;
}

TEST(StartSelection, EveryModePicksTheStartTheSceneCameFrom) {
  Scene s = GlossyScene();
  const std::map<std::string, Capture> scenes = {
      {"specular", NearCapture(s.model, s.specular, s.mean)},
      {"mean", NearCapture(s.model, s.mean, s.specular)}};
  for (const auto& [winner, capture] : scenes) {
    ASSERT_TRUE(ShowsHighlights(capture.images)) << winner;
    for (InitMode mode :
         {InitMode::kAdaptive, InitMode::kPublic, InitMode::kPaper}) {
      SCOPED_TRACE(winner + " scene, mode " +
                   std::to_string(static_cast<int>(mode)));
      auto r = Reconstruct(capture, &s.model, Options(mode), nullptr, nullptr);
      ASSERT_TRUE(r.ok()) << r.status().ToString();
      EXPECT_EQ(r->start, winner);
      EXPECT_EQ(r->iterations, kMain);
      if (mode != InitMode::kPaper) {
        EXPECT_EQ(r->trial_iterations, kTrial);
      }
    }
  }
}

// Adaptive continues the trial's winner where it stopped; public restarts
// the winner from its files (the trial's progress is dropped).
TEST(StartSelection, AdaptiveContinuesTheWinnerPublicRestartsIt) {
  Scene s = GlossyScene();
  const Capture capture = NearCapture(s.model, s.specular, s.mean);
  for (InitMode mode : {InitMode::kAdaptive, InitMode::kPublic}) {
    SCOPED_TRACE(mode == InitMode::kAdaptive ? "adaptive" : "public");
    auto r = Reconstruct(capture, &s.model, Options(mode), nullptr, nullptr);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    ASSERT_EQ(r->start, "specular");
    const auto trial = Records(*r, "trial", "specular");
    const auto main = Records(*r, "optimise", "specular");
    ASSERT_EQ(trial.size(), size_t(kTrial));
    ASSERT_EQ(main.size(), size_t(kMain));
    // The trial made progress, so the two behaviours differ.
    ASSERT_LT(trial.back().mse, 0.9 * trial.front().mse);
    if (mode == InitMode::kAdaptive) {
      // It starts where the trial's last step left it. (Losses are taken
      // before each step, and at lr 0.1 this tiny fit oscillates: that
      // last step went from 0.0017 to 0.0039, so no bound by trial.back.)
      EXPECT_LT(main.front().mse, 0.95 * trial.front().mse);
    } else {
      EXPECT_NEAR(main.front().mse, trial.front().mse,
                  1e-3 * trial.front().mse);
    }
  }
}

TEST(StartSelection, AdaptiveSkipsTheRaceWithoutHighlights) {
  Scene s{TinyModel(21, /*roughness=*/0.9, /*specular=*/-0.9), {}, {}};
  s.specular = FarLatent(s.model, 5);
  s.model.latent_const_w = s.specular.wplus;
  s.model.latent_const_noise = s.specular.noise;
  // Matte photos even of the specular start's own maps: the mean start.
  const Capture capture = RenderedCapture(MapsOf(s.model, s.specular), 5);
  ASSERT_FALSE(ShowsHighlights(capture.images));
  auto r = Reconstruct(capture, &s.model, Options(InitMode::kAdaptive), nullptr,
                       nullptr);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->start, "mean");
  EXPECT_EQ(r->trial_iterations, 0);
  EXPECT_TRUE(Records(*r, "trial", "mean").empty());
  EXPECT_EQ(Records(*r, "optimise", "mean").size(), size_t(kMain));
}

TEST(Reconstruct, TimeBudgetEndsTheRunEarlyWithItsResult) {
  Scene s = GlossyScene();
  const Capture capture = NearCapture(s.model, s.mean, s.specular);
  ReconstructOptions o = Options(InitMode::kMean);
  // Unbudgeted, 5000 steps take tens of seconds; the budget stops it soon.
  o.iterations = 5000;
  o.time_budget_s = 0.5;
  const auto t0 = std::chrono::steady_clock::now();
  auto r = Reconstruct(capture, &s.model, o, nullptr, nullptr);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_GT(r->iterations, 0);
  EXPECT_LT(r->iterations, 5000);
  EXPECT_LT(seconds, 10.0);
  EXPECT_TRUE(torch::isfinite(r->maps).all().item<bool>());
}

TEST(Reconstruct, VggTermIsPartOfTheLossWhenTheModelHasVgg) {
  Scene s = GlossyScene();
  s.model.vgg =
      Vgg19Features::FromStateDict(
          Vgg19Features::RandomStateDict(7, VggConvention::kTorchvision),
          VggConvention::kTorchvision)
          .value();
  const Capture capture = NearCapture(s.model, s.mean, s.specular);
  ReconstructOptions o = Options(InitMode::kMean);
  o.iterations = 3;
  auto r = Reconstruct(capture, &s.model, o, nullptr, nullptr);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const auto main = Records(*r, "optimise", "mean");
  ASSERT_EQ(main.size(), 3u);
  for (const auto& h : main) {
    EXPECT_GT(h.vgg, 0) << "iteration " << h.iteration;
    EXPECT_NEAR(h.total, h.mse + o.vgg_weight * h.vgg, 1e-6 * h.total)
        << "iteration " << h.iteration;
  }
  EXPECT_GT(r->final_vgg, 0);
}

}  // namespace
}  // namespace mg
