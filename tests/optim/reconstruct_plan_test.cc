// Reconstruct runs its plan: init modes, the carried light, the default
// refinement to the photos' size, typed progress events.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <set>

#include "core/engine/optim/reconstruct.h"
#include "core/engine/optim/starts.h"
#include "tests/optim/test_scene.h"
#include "tests/optim/tiny_model.h"

namespace mg {
namespace {

using testing::FarLatent;
using testing::MapsOf;
using testing::ProceduralMaps;
using testing::RenderedCapture;
using testing::Rmse;
using testing::TinyModel;

std::vector<int> Resolutions(const ReconstructResult& r) {
  std::vector<int> v;
  for (const auto& s : r.stages) v.push_back(s.resolution);
  return v;
}

// A tiny model whose latent_const files hold a latent far from the mean.
Model ModelWithConstFiles() {
  Model m = TinyModel(5);
  LatentStart far = FarLatent(m, 3);
  m.latent_const_w = far.wplus;
  m.latent_const_noise = far.noise;
  return m;
}

TEST(ReconstructPlan, InitConstWithMaterialGanRunsTheConstStartAlone) {
  Model model = ModelWithConstFiles();
  Capture c = RenderedCapture(MapsOf(model, MeanStart(model)), 4);
  ReconstructOptions o;
  o.init = InitMode::kConst;
  o.iterations = 5;
  auto r = Reconstruct(c, &model, o, nullptr, nullptr);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->start, "specular");
  EXPECT_EQ(r->trial_iterations, 0);
  ASSERT_EQ(r->history.size(), 5u);  // one start, no trials, no mean
  for (const auto& h : r->history) {
    EXPECT_EQ(h.start, "specular");
    EXPECT_EQ(h.stage, "optimise");
  }
  ASSERT_EQ(r->plan.stages.size(), 1u);
  EXPECT_EQ(r->plan.stages[0].starts, std::vector<std::string>{"specular"});
}

// Photos rendered under a brighter flash than the capture states, at twice
// the generator's size: the fitted light must carry into refinement, the
// re-renders and the held-out score.
TEST(ReconstructPlan, TheWinnersOptimisedLightRendersEverythingAfter) {
  Model model = TinyModel(5);
  namespace F = torch::nn::functional;
  auto truth = F::interpolate(MapsOf(model, FarLatent(model, 9)),
                              F::InterpolateFuncOptions()
                                  .size(std::vector<int64_t>{64, 64})
                                  .mode(torch::kBilinear)
                                  .align_corners(false));
  Capture c = RenderedCapture(truth, 5);
  {
    torch::NoGradGuard no_grad;
    FlashRenderer bright(c.lighting, 64);
    c.images = bright.Render(truth, torch::full({3}, 1950.0))[0].contiguous();
  }
  ReconstructOptions o;
  o.init = InitMode::kMean;
  o.iterations = 20;
  o.refine_iterations = 3;
  o.optimize_light = true;
  o.holdout = 1;
  auto r = Reconstruct(c, &model, o, nullptr, nullptr);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(Resolutions(*r), (std::vector<int>{32, 64}));
  ASSERT_EQ(r->light_power.numel(), 3);
  EXPECT_GT(r->light_power.min().item<double>(), 1500.5);  // moved up

  torch::NoGradGuard no_grad;
  Capture fitted = c.Select({0, 1, 2, 3});
  Lighting lit = fitted.lighting;
  lit.light_power = r->light_power.to(torch::kFloat64);
  auto with_fit = FlashRenderer(lit, 64).Render(r->maps)[0];
  auto with_capture = FlashRenderer(fitted.lighting, 64).Render(r->maps)[0];
  EXPECT_LT((r->renders - with_fit).abs().max().item<double>(), 1e-6);
  EXPECT_GT((r->renders - with_capture).abs().max().item<double>(), 2e-5);

  Capture held = c.Select({4});
  held.lighting.light_power = lit.light_power;
  EXPECT_NEAR(
      r->heldout_rmse,
      Rmse(FlashRenderer(held.lighting, 64).Render(r->maps)[0], held.images),
      1e-6);
  EXPECT_NE(r->summary_json.find("\"light_power\":["), std::string::npos);
}

ReconstructOptions PerPixel() {
  ReconstructOptions o;
  o.method = Method::kPerPixel;
  o.iterations = 3;
  o.working_resolution = 16;
  o.refine_iterations = 2;
  return o;
}

TEST(ReconstructPlan, DefaultRefinesToThePhotosSizeAndRefineZeroMeansNone) {
  Capture large = RenderedCapture(ProceduralMaps(64), 3);
  auto r = Reconstruct(large, nullptr, PerPixel(), nullptr, nullptr);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(Resolutions(*r), (std::vector<int>{16, 32, 64}));
  EXPECT_EQ(r->maps.size(-1), 64);
  EXPECT_EQ(r->iterations, 3);  // --iterations: the main fit's steps

  ReconstructOptions none = PerPixel();
  none.refine_resolutions = {0};
  r = Reconstruct(large, nullptr, none, nullptr, nullptr);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(Resolutions(*r), (std::vector<int>{16}));

  Capture at_working = RenderedCapture(ProceduralMaps(16), 3);
  r = Reconstruct(at_working, nullptr, PerPixel(), nullptr, nullptr);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(Resolutions(*r), (std::vector<int>{16}));
}

struct EventLog : ProgressSink {
  std::vector<ProgressEvent> events;
  void OnProgress(const ProgressEvent& e) override { events.push_back(e); }
};

TEST(ReconstructPlan, EventsCarryTheirKindAndTheSummaryItsOwnField) {
  Capture c = RenderedCapture(ProceduralMaps(32), 3);
  EventLog log;
  auto r = Reconstruct(c, nullptr, PerPixel(), &log, nullptr);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  std::map<ProgressKind, int> count;
  std::set<std::string> stages;
  for (const auto& e : log.events) {
    ++count[e.kind];
    if (e.kind == ProgressKind::kStage) {
      stages.insert(e.stage);
      EXPECT_EQ(e.iteration, 0);
    }
    if (e.kind == ProgressKind::kStep) {
      EXPECT_TRUE(e.message.empty());
    }
  }
  EXPECT_EQ(count[ProgressKind::kStep], static_cast<int>(r->history.size()));
  EXPECT_EQ(stages, (std::set<std::string>{"prepare", "optimise", "refine"}));
  ASSERT_EQ(count[ProgressKind::kDone], 1);
  const ProgressEvent& done = log.events.back();
  EXPECT_EQ(done.kind, ProgressKind::kDone);
  EXPECT_EQ(done.summary_json, r->summary_json);
  EXPECT_TRUE(done.message.empty());
  EXPECT_NE(r->summary_json.find("\"plan\":{\"builder\":\"perpixel\""),
            std::string::npos);
}

TEST(ReconstructPlan, PublicModeRefinesFromEightBitLanczosHandOffs) {
  Capture c = RenderedCapture(ProceduralMaps(32), 3);
  ReconstructOptions o = PerPixel();
  o.public_mode = true;
  o.refine_iterations = 1;
  auto r = Reconstruct(c, nullptr, o, nullptr, nullptr);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(Resolutions(*r), (std::vector<int>{16, 32}));
  EXPECT_EQ(r->plan.target_filter, ResampleFilter::kLanczos4Uint8);
  EXPECT_TRUE(torch::isfinite(r->maps).all().item<bool>());
}

}  // namespace
}  // namespace mg
