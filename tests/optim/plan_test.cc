#include "core/engine/optim/plan.h"

#include <gtest/gtest.h>

#include "core/engine/optim/reconstruct.h"

namespace mg {
namespace {

// A public-size model folder (generator 256^2 with VGG) and a 7-photo
// capture at `photo_resolution` with a highlight.
PlanFacts Facts(int photo_resolution = 1024, bool highlights = true) {
  PlanFacts f;
  f.photos = 7;
  f.photo_resolution = photo_resolution;
  f.highlights = highlights;
  f.has_generator = true;
  f.generator_resolution = 256;
  f.has_vgg = true;
  return f;
}

ReconstructionPlan Plan(const ReconstructOptions& o, const PlanFacts& f) {
  auto plan = BuildPlan(o, f);
  EXPECT_TRUE(plan.ok()) << plan.status().ToString();
  return plan.ok() ? *plan : ReconstructionPlan{};
}

std::vector<std::string> Names(const ReconstructionPlan& p) {
  std::vector<std::string> n;
  for (const auto& s : p.stages)
    n.push_back(s.name + "@" + std::to_string(s.resolution));
  return n;
}

using Strings = std::vector<std::string>;

TEST(Plan, TheDefaultLatentFitStopsOnAValidationViewWhenItCanSpareOne) {
  const auto p = Plan(ReconstructOptions{}, Facts());
  const StopRule& main = p.stages[1].stop;
  EXPECT_EQ(main.validation_views, kValidationStop.views);
  EXPECT_GT(main.validation_views, 0);
  EXPECT_DOUBLE_EQ(main.patience, kValidationStop.patience);
  EXPECT_EQ(main.min_steps, kValidationStop.min_steps);
  EXPECT_EQ(main.window, kValidationStop.least_patience);
  EXPECT_DOUBLE_EQ(main.rel_tolerance, kValidationStop.rel_tolerance);
  EXPECT_EQ(main.expected_steps, kValidationStop.expected_steps);
  EXPECT_EQ(main.plateau_halvings, kValidationStop.halvings);
  EXPECT_GT(main.plateau_halvings, 0);
  EXPECT_EQ(main.halving_patience, kValidationStop.halving_patience);
  EXPECT_EQ(main.last_after_halvings, kValidationStop.last_after_halvings);
  EXPECT_NE(p.ToText().find("half the rate"), std::string::npos);
  EXPECT_EQ(p.stages[0].stop.validation_views, 0);  // trials: fixed steps
  // Its best iterate makes the faster noise rate safe; without it, 1x.
  EXPECT_EQ(p.stages[1].noise_lr_scale, kValidationStop.noise_lr_scale);
  EXPECT_NE(p.ToText().find("validation view"), std::string::npos);
  // Three fitted views cannot spare one: the loss rule, and a note says so.
  PlanFacts few = Facts();
  few.photos = 3;
  const auto q = Plan(ReconstructOptions{}, few);
  EXPECT_EQ(q.stages[1].stop.validation_views, 0);
  // ... with the training-loss rule's own numbers, as the per-pixel fit.
  EXPECT_EQ(q.stages[1].stop.min_steps, kAdaptiveDefaults.min_iterations);
  EXPECT_EQ(q.stages[1].stop.window, kAdaptiveDefaults.window);
  EXPECT_EQ(q.stages[1].stop.expected_steps,
            kAdaptiveDefaults.expected_iterations);
  ReconstructOptions pixels;
  pixels.method = Method::kPerPixel;
  const StopRule pixel_stop = Plan(pixels, Facts()).stages[0].stop;
  EXPECT_EQ(pixel_stop.validation_views, 0);
  EXPECT_EQ(pixel_stop.min_steps, kAdaptiveDefaults.min_iterations);
  EXPECT_DOUBLE_EQ(pixel_stop.rel_tolerance, kAdaptiveDefaults.rel_tolerance);
  bool noted = false;
  for (const auto& n : q.notes)
    noted = noted || n.find("too few to spare") != std::string::npos;
  EXPECT_TRUE(noted);
  EXPECT_EQ(q.stages[1].noise_lr_scale, 1);
  ReconstructOptions fixed;
  fixed.iterations = 150;
  EXPECT_EQ(Plan(fixed, Facts()).stages[1].noise_lr_scale, 1);
  ReconstructOptions asked;
  asked.noise_lr_scale = 3;
  EXPECT_EQ(Plan(asked, Facts()).stages[1].noise_lr_scale, 3);
  // Fixed schedules (public, paper) never split their views.
  ReconstructOptions pub;
  pub.init = InitMode::kPublic;
  pub.iterations = kPublicDefaults.iterations;
  for (const auto& st : Plan(pub, Facts()).stages)
    EXPECT_EQ(st.stop.validation_views, 0) << st.name;
}

TEST(Plan, DefaultOnASevenPhoto1024CaptureTrialsFitsAndRefinesTo1024) {
  const auto p = Plan(ReconstructOptions{}, Facts());
  EXPECT_EQ(p.builder, "adaptive");
  EXPECT_EQ(Names(p), (Strings{"trial@256", "optimise@256", "refine@512",
                               "refine@1024"}));
  const PlanStage& trial = p.stages[0];
  EXPECT_EQ(trial.kind, StageKind::kTrial);
  EXPECT_EQ(trial.starts, (Strings{"mean", "specular"}));
  EXPECT_EQ(trial.winner, TrialWinner::kLowestTotalContinues);
  EXPECT_EQ(trial.stop.max_steps, kAdaptiveDefaults.trial_iterations);
  EXPECT_FALSE(trial.stop.adaptive);
  const PlanStage& main = p.stages[1];
  EXPECT_EQ(main.starts, (Strings{"winner"}));
  EXPECT_TRUE(main.stop.adaptive);
  EXPECT_EQ(main.stop.max_steps, kAdaptiveDefaults.max_iterations);
  EXPECT_EQ(main.optimizer, kAdaptiveDefaults.optimizer);
  // The measured momentum decay in the latent stages only.
  EXPECT_EQ(trial.adam_beta1, kAdaptiveDefaults.adam_beta1);
  EXPECT_EQ(main.adam_beta1, kAdaptiveDefaults.adam_beta1);
  EXPECT_TRUE(main.loss.vgg);
  EXPECT_EQ(main.loss.black_leak > 0, true);
  for (int i : {2, 3}) {
    const PlanStage& r = p.stages[i];
    EXPECT_EQ(r.variables, WorkKind::kPixels);
    EXPECT_FALSE(r.loss.vgg);
    EXPECT_EQ(r.optimizer, OptimizerMode::kAdam);
    EXPECT_EQ(r.stop.max_steps, kAdaptiveDefaults.refine_iterations);
    EXPECT_EQ(r.pixel_param, PixelParam::kDirect);
    EXPECT_EQ(r.adam_beta1, kTorchAdamBeta1);
  }
  EXPECT_EQ(p.target_filter, ResampleFilter::kArea);
  EXPECT_EQ(p.final_resolution(), 1024);
}

TEST(Plan, BuildersDifferInStartSelectionOnly) {
  ReconstructOptions pub, paper;
  pub.init = InitMode::kPublic;
  paper.init = InitMode::kPaper;
  const auto pp = Plan(pub, Facts(256));
  const auto pa = Plan(paper, Facts(256));
  EXPECT_EQ(pp.builder, "public");
  EXPECT_EQ(Names(pp), (Strings{"trial@256", "optimise@256"}));
  EXPECT_EQ(pp.stages[0].winner, TrialWinner::kLastMseRestarts);
  EXPECT_EQ(pp.stages[1].starts, (Strings{"winner"}));
  EXPECT_EQ(pa.builder, "paper");
  EXPECT_EQ(Names(pa), (Strings{"optimise@256"}));                // no trials
  EXPECT_EQ(pa.stages[0].starts, (Strings{"mean", "specular"}));  // batched
}

TEST(Plan, PublicModeUsesLanczosTargetsAndEightBitHandOffs) {
  ReconstructOptions o;
  o.init = InitMode::kPublic;
  o.public_mode = true;
  const auto p = Plan(o, Facts());
  EXPECT_EQ(p.target_filter, ResampleFilter::kLanczos4Uint8);
  EXPECT_EQ(p.stages[1].loss.black_leak, 0);
  EXPECT_TRUE(p.stages[2].quantise_8bit);
  EXPECT_FALSE(Plan(ReconstructOptions{}, Facts()).stages[2].quantise_8bit);
}

TEST(Plan, InitConstWithMaterialGanRunsOneStartWithoutTrials) {
  ReconstructOptions o;
  o.init = InitMode::kConst;
  const auto p = Plan(o, Facts(256));
  ASSERT_EQ(Names(p), (Strings{"optimise@256"}));
  EXPECT_EQ(p.stages[0].starts, (Strings{"specular"}));
}

TEST(Plan, WithoutHighlightsTheAdaptivePlanHasNoTrialsAndItsWorkCountsNone) {
  ReconstructOptions o;
  o.refine_resolutions = {0};
  const auto with = Plan(o, Facts(1024, true));
  const auto without = Plan(o, Facts(1024, false));
  EXPECT_EQ(Names(without), (Strings{"optimise@256"}));
  EXPECT_EQ(without.stages[0].starts, (Strings{"mean"}));
  ASSERT_FALSE(without.notes.empty());
  // Seven views spare one for validation: its rule's planned steps.
  const double main = kValidationStop.expected_steps;
  const auto w = PlanWork(without);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_DOUBLE_EQ(w[0].units, main);
  const auto t = PlanWork(with);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_DOUBLE_EQ(t[0].units, 2.0 * kAdaptiveDefaults.trial_iterations);
  EXPECT_DOUBLE_EQ(t[1].units, main);
}

TEST(Plan, WorkWeighsRefinementByPixelsAndSecondsByKind) {
  ReconstructOptions o;
  o.iterations = 100;
  o.init = InitMode::kMean;
  const auto p = Plan(o, Facts(1024));
  const auto w = PlanWork(p);
  ASSERT_EQ(w.size(), 3u);
  EXPECT_DOUBLE_EQ(w[0].units, 100);
  EXPECT_EQ(w[1].kind, WorkKind::kPixels);
  EXPECT_DOUBLE_EQ(w[1].units, 20 * 4);
  EXPECT_DOUBLE_EQ(w[2].units, 20 * 16);
  EXPECT_DOUBLE_EQ(EstimateSeconds(p, 2.0, 0.5), 100 * 2.0 + 400 * 0.5);
}

TEST(Plan, RefinementDefaultsToThePhotosSizeUpTo1024) {
  // At the working size: nothing to refine.
  EXPECT_EQ(Names(Plan(ReconstructOptions{}, Facts(256))),
            (Strings{"trial@256", "optimise@256"}));
  EXPECT_EQ(RefineResolutions({}, 0, 256, 512), (std::vector<int>{512}));
  EXPECT_EQ(RefineResolutions({}, 0, 256, 768), (std::vector<int>{512}));
  EXPECT_EQ(RefineResolutions({}, 0, 256, 4096), (std::vector<int>{512, 1024}));
  // Asked for: explicit resolutions or an output size above 1024.
  EXPECT_EQ(RefineResolutions({2048}, 0, 256, 4096), (std::vector<int>{2048}));
  EXPECT_EQ(RefineResolutions({}, 2048, 256, 4096),
            (std::vector<int>{512, 1024, 2048}));
  EXPECT_EQ(RefineResolutions({}, 512, 256, 4096), (std::vector<int>{512}));
  // {0}: none; resolutions at or below the working size are skipped.
  EXPECT_TRUE(RefineResolutions({0}, 0, 256, 1024).empty());
  EXPECT_EQ(RefineResolutions({256, 1024}, 0, 256, 1024),
            (std::vector<int>{1024}));
}

TEST(Plan, RefineZeroMeansNoneForBothMethods) {
  ReconstructOptions o;
  o.refine_resolutions = {0};
  EXPECT_EQ(Plan(o, Facts()).stages.size(), 2u);
  o.method = Method::kPerPixel;
  const auto p = Plan(o, Facts());
  EXPECT_EQ(Names(p), (Strings{"optimise@256"}));
  EXPECT_EQ(p.builder, "perpixel");
  EXPECT_EQ(p.stages[0].starts, (Strings{"const"}));
}

TEST(Plan, PerPixelDefaultRefinesFromItsWorkingSize) {
  ReconstructOptions o;
  o.method = Method::kPerPixel;
  o.working_resolution = 128;
  const auto p = Plan(o, Facts(1024));
  EXPECT_EQ(Names(p), (Strings{"optimise@128", "refine@256", "refine@512",
                               "refine@1024"}));
  EXPECT_EQ(p.stages[0].pixel_param, PixelParam::kBounded);
  EXPECT_TRUE(p.stages[0].loss.pixel_priors);
}

TEST(Plan, IterationsStayTheMainFitsStepsPerStart) {
  ReconstructOptions o;
  o.iterations = 400;
  const auto p = Plan(o, Facts());
  EXPECT_EQ(p.stages[0].stop.max_steps, kAdaptiveDefaults.trial_iterations);
  EXPECT_EQ(p.stages[1].stop.max_steps, 400);
  EXPECT_FALSE(p.stages[1].stop.adaptive);
  EXPECT_EQ(p.stages[2].stop.max_steps, kAdaptiveDefaults.refine_iterations);
}

TEST(Plan, MaterialGanWithoutAGeneratorIsAFailedPrecondition) {
  PlanFacts f = Facts();
  f.has_generator = false;
  auto plan = BuildPlan(ReconstructOptions{}, f);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.status().code(), StatusCode::kFailedPrecondition);
}

TEST(Plan, TextAndJsonNameEveryStage) {
  const auto p = Plan(ReconstructOptions{}, Facts());
  const std::string text = p.ToText(), json = p.ToJson();
  for (const char* s : {"trial", "optimise", "refine", "estimated cost"})
    EXPECT_NE(text.find(s), std::string::npos) << s;
  EXPECT_NE(json.find("\"builder\":\"adaptive\""), std::string::npos);
  EXPECT_NE(json.find("\"resolution\":1024"), std::string::npos);
}

}  // namespace
}  // namespace mg
