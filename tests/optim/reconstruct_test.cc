#include "core/engine/optim/reconstruct.h"

#include <gtest/gtest.h>
#include <torch/torch.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <set>

#include "core/engine/device.h"
#include "core/engine/optim/fit_checkpoint.h"
#include "core/engine/optim/pixel_maps.h"
#include "core/engine/svbrdf_maps.h"
#include "core/io/capture_io.h"
#include "tests/optim/test_scene.h"
#include "tests/optim/tiny_model.h"

namespace mg {
namespace {

using testing::ClampedLikeTheLatentPath;
using testing::ProceduralMaps;
using testing::RenderedCapture;
using testing::Rmse;
using testing::SevenLights;
using testing::TinyModel;

// Maps of a random latent and noise of `model`, as the optimiser clamps them.
torch::Tensor GroundTruthMaps(const Model& model, int64_t seed) {
  torch::manual_seed(seed);
  torch::NoGradGuard no_grad;
  const auto& g = *model.generator;
  auto w = g.BroadcastAndTruncate(
      g.Mapping(torch::randn({1, g.architecture().z_dim})));
  // Stay near the mean so the scene is reachable: halfway to a random w.
  w = 0.5 * (w + model.MeanLatent());
  std::vector<torch::Tensor> noise;
  for (auto& n : g.ZeroNoise(1)) noise.push_back(0.5 * torch::randn_like(n));
  return ClampedLikeTheLatentPath(g.Synthesis(w, noise));
}

double RenderError(const torch::Tensor& maps, const Capture& capture) {
  torch::NoGradGuard no_grad;
  FlashRenderer r(capture.lighting, maps.size(-1));
  return Rmse(r.Render(maps)[0], capture.images);
}

double PixelMapsConstRenderError(const Capture& c) {
  return RenderError(PixelMaps::ConstInit(c.resolution(), torch::kFloat32), c);
}

// device = cpu named explicitly is the default job. Read back every 10
// steps (as on a GPU), the main fit copies to the host once per read plus
// its final evaluation, and with a fixed step count takes the same steps.
TEST(Reconstruct, ExplicitCpuAndDeferredReadsGiveTheSameMaps) {
  Model model = TinyModel(3);
  Capture capture = RenderedCapture(GroundTruthMaps(model, 11), 5);
  ReconstructOptions o;
  o.method = Method::kMaterialGan;
  o.init = InitMode::kMean;
  o.iterations = 40;
  o.refine_resolutions = {0};
  std::vector<torch::Tensor> maps;
  std::vector<int64_t> reads;
  for (int variant = 0; variant < 3; ++variant) {
    if (variant == 1) o.device = torch::Device("cpu");
    if (variant == 2) o.host_read_every = 10;
    const int64_t before = HostReadCount();
    auto result = Reconstruct(capture, &model, o, nullptr, nullptr);
    ASSERT_TRUE(result.ok()) << result.status().ToString();
    reads.push_back(HostReadCount() - before);
    maps.push_back(result->maps);
    EXPECT_TRUE(result->maps.device().is_cpu());
  }
  EXPECT_TRUE(torch::equal(maps[0], maps[1]));
  EXPECT_TRUE(torch::equal(maps[0], maps[2]));
  EXPECT_EQ(reads[0], 40 + 1);
  EXPECT_EQ(reads[2], 40 / 10 + 1);
}

TEST(Reconstruct, MaterialGanRecoversInManifoldMapsFromTheMeanStart) {
  Model model = TinyModel(3);
  auto truth = GroundTruthMaps(model, 11);
  Capture all = RenderedCapture(truth, 7);
  ReconstructOptions o;
  o.method = Method::kMaterialGan;
  o.init = InitMode::kMean;
  o.iterations = 150;
  o.holdout = 2;
  auto result = Reconstruct(all, &model, o, nullptr, nullptr);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  torch::NoGradGuard no_grad;
  auto start_maps = ClampedLikeTheLatentPath(model.generator->Synthesis(
      model.MeanLatent(), model.generator->ZeroNoise(1)));
  const double start_map_rmse = Rmse(start_maps, truth);
  const double final_map_rmse = Rmse(result->maps, truth);
  // Five collocated flash views leave some diffuse/specular trade-off
  // unresolved, so maps converge less tightly than renders do.
  EXPECT_LT(final_map_rmse, 0.7 * start_map_rmse);
  Capture fitted = all.Select({0, 1, 2, 3, 4});
  EXPECT_LT(Rmse(result->renders, fitted.images),
            0.25 * RenderError(start_maps, fitted));
  // Novel views: the two held-out lights.
  Capture held = all.Select({5, 6});
  EXPECT_LT(result->heldout_rmse, 0.5 * RenderError(start_maps, held));
  EXPECT_EQ(result->start, "mean");
  EXPECT_EQ(result->iterations, 150);
  EXPECT_NE(result->summary_json.find("\"method\":\"materialgan\""),
            std::string::npos);
  EXPECT_NE(result->summary_json.find("MSE only"), std::string::npos);
}

const PlanStage& MainFit(const ReconstructionPlan& plan) {
  for (const auto& st : plan.stages)
    if (st.kind == StageKind::kMainFit) return st;
  ADD_FAILURE() << "no main fit in " << plan.ToText();
  return plan.stages.front();
}

// The default latent fit stops on the last fitted view, which it does not
// fit: changing that photo leaves every latent loss as it was until the
// stop, and with the split turned off the same change moves them at once.
TEST(Reconstruct, TheDefaultLatentFitScoresItsValidationViewWithoutFittingIt) {
  Model model = TinyModel(3);
  const Capture capture = RenderedCapture(GroundTruthMaps(model, 11), 7);
  Capture changed = capture;
  changed.images = capture.images.clone();
  changed.images[6].fill_(0.9);
  ReconstructOptions o;
  o.method = Method::kMaterialGan;
  o.trial_iterations = 10;
  o.max_iterations = 300;
  o.refine_resolutions = {0};
  // A halving restarts from the best iterate by this score, so the runs
  // would part there; without it the score only decides where they stop.
  o.validation_halvings = 0;
  auto a = Reconstruct(capture, &model, o, nullptr, nullptr);
  auto b = Reconstruct(changed, &model, o, nullptr, nullptr);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(MainFit(a->plan).stop.validation_views, 1);
  EXPECT_GT(a->best_iteration, 0);
  EXPECT_LE(a->best_iteration, a->iterations);
  EXPECT_LT(a->iterations, o.max_iterations);
  EXPECT_NE(a->summary_json.find("\"best_iteration\":"), std::string::npos);
  // Trial and main-fit losses agree step by step while both runs fit.
  const size_t common = std::min(a->history.size(), b->history.size());
  ASSERT_GT(common, 20u);
  for (size_t i = 0; i < common; ++i)
    ASSERT_EQ(a->history[i].total, b->history[i].total) << i;
  o.validation_views = 0;
  auto c = Reconstruct(changed, &model, o, nullptr, nullptr);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(MainFit(c->plan).stop.validation_views, 0);
  EXPECT_NE(c->history[0].total, a->history[0].total);
}

// The polish stage (refine_at_working): per-pixel steps on the decoded
// latent maps at the working resolution, which fit the photos better than
// the generator's maps alone, and stay in the encoded range.
TEST(Reconstruct, PolishFitsTheLatentMapsFurtherAtTheWorkingResolution) {
  Model model = TinyModel(3);
  Capture all = RenderedCapture(GroundTruthMaps(model, 11), 5);
  ReconstructOptions o;
  o.method = Method::kMaterialGan;
  o.init = InitMode::kMean;
  o.iterations = 30;
  o.holdout = 1;
  o.refine_resolutions = {};
  o.refine_iterations = 40;
  auto latent_only = Reconstruct(all, &model, o, nullptr, nullptr);
  o.refine_at_working = true;
  auto polished = Reconstruct(all, &model, o, nullptr, nullptr);
  ASSERT_TRUE(latent_only.ok()) << latent_only.status().ToString();
  ASSERT_TRUE(polished.ok()) << polished.status().ToString();

  // It starts where the latent fit ended: the hand-off keeps the maps
  // (tilts past the bounded form's 0.85 disk and saturated channels
  // included), so its first step's loss is the fit's last one.
  double last_latent_mse = -1, first_polish_mse = -1;
  int polish_steps = 0;
  for (const auto& r : polished->history) {
    if (r.stage == "polish") {
      if (polish_steps++ == 0) first_polish_mse = r.mse;
      EXPECT_EQ(r.resolution, polished->plan.working_resolution);
    } else {
      last_latent_mse = r.mse;
    }
  }
  EXPECT_LT(first_polish_mse, 1.2 * last_latent_mse)
      << "the polish lost the latent fit at its start";
  EXPECT_EQ(polish_steps, 40);
  for (const auto& r : latent_only->history) EXPECT_NE(r.stage, "polish");
  EXPECT_EQ(polished->maps.size(-1), latent_only->maps.size(-1));

  const Capture fitted = all.Select({0, 1, 2, 3});
  const double before = Rmse(latent_only->renders, fitted.images);
  const double after = Rmse(polished->renders, fitted.images);
  EXPECT_LT(after, 0.9 * before) << "before " << before << " after " << after;
  EXPECT_LE(polished->maps.abs().max().item<double>(), 1.0);
}

TEST(Reconstruct, PaperModePicksTheStartWithTheLowerFinalLoss) {
  Model model = TinyModel(5);
  Capture c = RenderedCapture(GroundTruthMaps(model, 2), 4);
  ReconstructOptions o;
  o.method = Method::kMaterialGan;
  o.init = InitMode::kPaper;
  o.iterations = 20;
  o.cache_dir = ::testing::TempDir() + "/mg_paper_cache";
  auto result = Reconstruct(c, &model, o, nullptr, nullptr);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  // The final evaluation isn't in the history; re-derive each start's last
  // recorded loss and check the winner is the lower one.
  std::map<std::string, double> last;
  for (const auto& r : result->history) last[r.start] = r.total;
  ASSERT_EQ(last.size(), 2u);
  const std::string lower =
      last["mean"] < last["specular"] ? "mean" : "specular";
  EXPECT_EQ(result->start, lower);
  EXPECT_EQ(result->history.size(), 40u);  // 20 steps x 2 starts, one batch
}

TEST(Reconstruct, PerPixelFitsProceduralMapsWithoutDeadPixels) {
  auto truth = ProceduralMaps(32);
  Capture c = RenderedCapture(truth, 7);
  ReconstructOptions o;
  o.method = Method::kPerPixel;
  o.init = InitMode::kConst;
  o.iterations = 150;
  o.working_resolution = 32;
  auto result = Reconstruct(c, nullptr, o, nullptr, nullptr);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  auto start = PixelMapsConstRenderError(c);
  const double final_err = Rmse(result->renders, c.images);
  EXPECT_LT(final_err, 0.3 * start);
  // No pixel renders black in every view.
  auto darkest = std::get<0>(result->renders.amax(1).amax(0).view(-1).min(0));
  EXPECT_GT(darkest.item<double>(), 0.02);
  EXPECT_TRUE(torch::isfinite(result->maps).all().item<bool>());
}

// Per-pixel at 16^2, then refinement stages at 32^2 and 64^2.
ReconstructOptions RefinedPerPixel(int iterations, int refine_iterations) {
  ReconstructOptions o;
  o.method = Method::kPerPixel;
  o.iterations = iterations;
  o.working_resolution = 16;
  o.refine_resolutions = {32, 64};
  o.refine_iterations = refine_iterations;
  return o;
}

TEST(Reconstruct, RefinementAddsStagesUpToTheRequestedResolution) {
  Capture c = RenderedCapture(ProceduralMaps(64), 3);
  const ReconstructOptions o = RefinedPerPixel(5, 3);
  auto result = Reconstruct(c, nullptr, o, nullptr, nullptr);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  ASSERT_EQ(result->stages.size(), 3u);
  EXPECT_EQ(result->stages[2].resolution, 64);
  EXPECT_EQ(result->maps.size(-1), 64);
  EXPECT_EQ(result->iterations, 5);  // main run; refinement is in history
  std::set<int> refined;
  for (const auto& r : result->history)
    if (r.stage == "refine") refined.insert(r.resolution);
  EXPECT_EQ(refined, (std::set<int>{32, 64}));
}

// The public hand-off into refinement (reconstruct.cc, UpsampleMaps): the
// maps go through 8-bit PNGs, floored, and a Lanczos-4 resize in 8 bits, so
// a refinement that takes no step returns maps on the 8-bit grid, about
// half a level below the main fit's maps on average (the floor); the float
// hand-off keeps them off the grid.
TEST(Reconstruct, PublicModeHandsRefinementEightBitFlooredMaps) {
  Capture c = RenderedCapture(ProceduralMaps(32), 3);
  ReconstructOptions o = RefinedPerPixel(5, 0);
  o.refine_resolutions = {32};
  auto float_handoff = Reconstruct(c, nullptr, o, nullptr, nullptr);
  o.public_mode = true;
  auto public_handoff = Reconstruct(c, nullptr, o, nullptr, nullptr);
  ASSERT_TRUE(float_handoff.ok()) << float_handoff.status().ToString();
  ASSERT_TRUE(public_handoff.ok()) << public_handoff.status().ToString();
  ASSERT_EQ(public_handoff->stages.size(), 2u);
  ASSERT_EQ(public_handoff->stages[0].resolution, 16);
  // Every channel but the renormalised normals: diffuse, roughness, specular.
  auto levels = [](const torch::Tensor& maps) {
    using torch::indexing::Slice;
    auto kept = torch::cat({maps.index({Slice(), Slice(0, 3)}),
                            maps.index({Slice(), Slice(5, 9)})},
                           1);
    return (kept.to(torch::kFloat64) + 1) / 2 * 255;
  };
  auto off_grid = [](const torch::Tensor& v) {
    return ((v - v.round()).abs() > 1e-3)
        .to(torch::kFloat64)
        .mean()
        .item<double>();
  };
  const torch::Tensor handed = levels(public_handoff->maps);
  EXPECT_EQ(off_grid(handed), 0);
  EXPECT_GT(off_grid(levels(float_handoff->maps)), 0.9);
  const double floor_shift =
      levels(public_handoff->stages[0].maps).mean().item<double>() -
      handed.mean().item<double>();
  EXPECT_GT(floor_shift, 0.3) << "8-bit levels: floored, not rounded";
  EXPECT_LT(floor_shift, 0.7);
}

struct EventLog : ProgressSink {
  std::vector<ProgressEvent> events;
  void OnProgress(const ProgressEvent& e) override { events.push_back(e); }
};

TEST(Reconstruct, EtaWeighsRefinementStepsByTheirPixels) {
  Capture c = RenderedCapture(ProceduralMaps(64), 3);
  const ReconstructOptions o = RefinedPerPixel(6, 2);
  EventLog log;
  ASSERT_TRUE(Reconstruct(c, nullptr, o, &log, nullptr).ok());
  // At the main run's last step the mean step so far is a working-resolution
  // step; 2 steps at 32^2 and 2 at 64^2 remain: (2 * 4 + 2 * 16) of them.
  double sum = 0;
  int steps = 0;
  const ProgressEvent* last_main = nullptr;
  for (const auto& e : log.events) {
    if (e.stage == "refine" || e.step_seconds <= 0) continue;
    sum += e.step_seconds;
    ++steps;
    last_main = &e;
  }
  ASSERT_EQ(steps, 6);
  EXPECT_NEAR(last_main->eta_seconds, 40 * sum / steps, 1e-6 * sum);
  const ProgressEvent* last = nullptr;
  for (const auto& e : log.events)
    if (e.step_seconds > 0) last = &e;
  EXPECT_EQ(last->stage, "refine");
  EXPECT_EQ(last->eta_seconds, 0);
}

// Cancels the run at one refinement step, as a server kill would end it.
struct CancelInRefine : EventLog {
  CancelToken* token;
  int resolution, iteration;
  CancelInRefine(CancelToken* t, int r, int i)
      : token(t), resolution(r), iteration(i) {}
  void OnProgress(const ProgressEvent& e) override {
    EventLog::OnProgress(e);
    if (e.stage == "refine" && e.resolution == resolution &&
        e.iteration == iteration)
      token->Cancel();
  }
};

TEST(Reconstruct, RefinementResumesFromItsOwnCheckpoint) {
  Capture c = RenderedCapture(ProceduralMaps(64), 3);
  ReconstructOptions o = RefinedPerPixel(5, 6);
  const auto ref = Reconstruct(c, nullptr, o, nullptr, nullptr);
  ASSERT_TRUE(ref.ok()) << ref.status().ToString();

  const auto dir = std::filesystem::temp_directory_path() /
                   ("mg_refine_ckpt_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  o.checkpoint_path = (dir / "checkpoint.pt").string();
  o.checkpoint_every = 2;
  CancelToken token;
  CancelInRefine stop(&token, 64, 5);
  EXPECT_FALSE(Reconstruct(c, nullptr, o, &stop, &token).ok());

  EventLog resumed;
  const auto out = Reconstruct(c, nullptr, o, &resumed, nullptr);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  std::map<int, int> first_refine_step;  // resolution -> first iteration
  for (const auto& e : resumed.events)
    if (e.stage == "refine" && e.step_seconds > 0)
      first_refine_step.emplace(e.resolution, e.iteration);
  // 32^2 was done (saved at its 6th step); 64^2 goes on after its 4th.
  EXPECT_EQ(first_refine_step.count(32), 0u);
  EXPECT_EQ(first_refine_step[64], 5);
  EXPECT_TRUE(torch::allclose(out->maps, ref->maps, 1e-5, 1e-6));
  RemoveFitCheckpoints(o.checkpoint_path);
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  std::filesystem::remove_all(dir);
}

TEST(Reconstruct, RejectsAHoldoutThatLeavesNothingToFit) {
  Capture c = RenderedCapture(ProceduralMaps(8), 2);
  ReconstructOptions o;
  o.method = Method::kPerPixel;
  o.holdout = 2;
  auto result = Reconstruct(c, nullptr, o, nullptr, nullptr);
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.status().code(), StatusCode::kInvalidArgument);
}

TEST(Reconstruct, MaterialGanWithoutAModelIsAFailedPrecondition) {
  Capture c = RenderedCapture(ProceduralMaps(8), 2);
  ReconstructOptions o;
  o.method = Method::kMaterialGan;
  auto result = Reconstruct(c, nullptr, o, nullptr, nullptr);
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.status().code(), StatusCode::kFailedPrecondition);
}

TEST(Reconstruct, PerPixelOnCardsBlueFitsFarBetterThanTheConstantStart) {
  auto capture =
      LoadCapture(std::string(MG_SOURCE_DIR) + "/samples/cards-blue");
  ASSERT_TRUE(capture.ok()) << capture.status().ToString();
  ReconstructOptions o;
  o.method = Method::kPerPixel;
  o.iterations = 150;
  o.working_resolution = 64;
  o.refine_resolutions = {0};  // scored at the working size
  auto result = Reconstruct(*capture, nullptr, o, nullptr, nullptr);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  auto targets = ResampleImages(capture->images, 64);
  FlashRenderer r(capture->lighting, 64);
  torch::NoGradGuard no_grad;
  auto start =
      Rmse(r.Render(PixelMaps::ConstInit(64, torch::kFloat32))[0], targets);
  EXPECT_LT(Rmse(result->renders, targets), 0.4 * start);
}

}  // namespace
}  // namespace mg
