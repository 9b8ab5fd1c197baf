#include "core/engine/optim/plan.h"

#include <algorithm>
#include <cstdio>

#include "core/engine/json_writer.h"
#include "core/engine/model.h"
#include "core/engine/optim/reconstruct.h"

namespace mg {

namespace {

// Leak under the black clamp for the project's own modes (see ImageLoss).
constexpr double kBlackLeak = 0.01;
constexpr char kWinner[] = "winner";
constexpr char kPrevious[] = "previous";
// Fewer fitted views than this after the validation split: the latent fit
// keeps them all and stops on its training loss.
constexpr int kMinViewsLeftToFit = 3;

// How each init mode chooses its starts: the builders side by side. The
// numbers (steps, rates, optimiser) come from the options, which start from
// defaults.h.
struct StartSelection {
  InitMode mode;
  const char* builder;
  std::vector<std::string> trial_starts;  // empty: no trials
  TrialWinner winner;
  std::vector<std::string> main_starts;  // batched when several
  // Main-fit starts when the photos show no highlight (no trials run);
  // empty: as with highlights.
  std::vector<std::string> without_highlights;
};

const std::vector<StartSelection>& StartSelections() {
  using W = TrialWinner;
  static const std::vector<StartSelection> kTable = {
      // mode             builder     trials                winner
      //                  main fit                 without highlights
      {InitMode::kAdaptive,
       "adaptive",
       {"mean", "specular"},
       W::kLowestTotalContinues,
       {kWinner},
       {"mean"}},
      {InitMode::kPublic,
       "public",
       {"mean", "specular"},
       W::kLastMseRestarts,
       {kWinner},
       {}},
      {InitMode::kPaper, "paper", {}, W::kNone, {"mean", "specular"}, {}},
      {InitMode::kMean, "single", {}, W::kNone, {"mean"}, {}},
      {InitMode::kSpecular, "single", {}, W::kNone, {"specular"}, {}},
      {InitMode::kConst, "single", {}, W::kNone, {"specular"}, {}},
      {InitMode::kRandom, "single", {}, W::kNone, {"random"}, {}},
  };
  return kTable;
}

StopRule FixedSteps(int steps) {
  StopRule s;
  s.max_steps = steps;
  s.expected_steps = steps;
  return s;
}

StopRule MainStop(const ReconstructOptions& o) {
  if (o.iterations > 0) return FixedSteps(o.iterations);
  StopRule s;
  s.adaptive = true;
  s.max_steps = o.max_iterations;
  s.min_steps = std::min(o.min_iterations, o.max_iterations);
  s.rel_tolerance = o.rel_tolerance;
  s.window = o.window;
  s.expected_steps =
      std::clamp(o.expected_iterations, s.min_steps, s.max_steps);
  return s;
}

// The adaptive latent fit `main` stops on validation views when the
// capture has enough to spare one; trials fit the same views.
void SplitValidation(const ReconstructOptions& o, const PlanFacts& f,
                     PlanStage& main, std::vector<std::string>& notes) {
  if (!main.stop.adaptive || o.validation_views <= 0) return;
  if (f.photos - o.validation_views < kMinViewsLeftToFit) {
    notes.push_back(std::to_string(f.photos) +
                    " fitted views are too few to spare " +
                    std::to_string(o.validation_views) +
                    " for validation: the latent fit stops on its loss");
    return;
  }
  StopRule& stop = main.stop;
  stop.validation_views = o.validation_views;
  stop.min_steps = std::min(o.validation_min_iterations, stop.max_steps);
  stop.rel_tolerance = o.validation_tolerance;
  stop.patience = o.validation_patience;
  stop.window = o.validation_least_patience;
  stop.plateau_halvings = o.validation_halvings;
  stop.halving_patience = o.validation_halving_patience;
  stop.last_after_halvings = o.validation_last_after_halvings;
  stop.expected_steps = std::clamp(o.validation_expected_iterations,
                                   stop.min_steps, stop.max_steps);
  if (o.noise_lr_scale <= 0)
    main.noise_lr_scale = kValidationStop.noise_lr_scale;
  notes.push_back("the latent fit stops on the last " +
                  std::to_string(o.validation_views) + " of " +
                  std::to_string(f.photos) +
                  " fitted views, which it does not fit; refinement fits all");
}

PlanStage LatentStage(const ReconstructOptions& o, const PlanFacts& f,
                      StageKind kind, std::vector<std::string> starts) {
  PlanStage s;
  s.kind = kind;
  s.name = kind == StageKind::kTrial ? stage::kTrial : stage::kOptimise;
  s.variables = WorkKind::kLatent;
  s.starts = std::move(starts);
  s.resolution = f.generator_resolution;
  s.optimizer = o.optimizer;
  s.lr = o.lr;
  s.adam_beta1 = o.adam_beta1;
  s.schedule = o.schedule;
  s.loss.vgg = f.has_vgg && o.vgg_weight > 0;
  s.loss.vgg_weight = s.loss.vgg ? o.vgg_weight : 0;
  s.loss.vgg_views = o.public_mode ? 0 : o.vgg_views;
  s.loss.black_leak = o.public_mode ? 0 : kBlackLeak;
  if (kind == StageKind::kTrial) {
    s.stop = FixedSteps(o.trial_iterations);
  } else {
    s.stop = MainStop(o);
    s.lr_decay = o.lr_decay;
    s.lr_final = o.lr_final;
    s.warmup_steps = o.warmup_steps;
    s.noise_lr_scale = o.noise_lr_scale > 0 ? o.noise_lr_scale : 1;
  }
  return s;
}

PlanStage PixelStage(const ReconstructOptions& o, StageKind kind,
                     const std::string& start, int resolution) {
  PlanStage s;
  s.kind = kind;
  s.variables = WorkKind::kPixels;
  s.starts = {start};
  s.resolution = resolution;
  s.optimizer = o.optimizer;
  switch (kind) {
    case StageKind::kMainFit:
      s.name = stage::kOptimise;
      s.pixel_param =
          o.public_mode ? PixelParam::kDirect : PixelParam::kBounded;
      s.lr = o.public_mode ? o.refine_lr : o.pixel_lr;
      s.stop = MainStop(o);
      break;
    case StageKind::kPolish:
      s.name = stage::kPolish;
      // Direct, as refinement is: the bounded form (pixel_maps.h) cannot
      // hold latent maps tilted past its disk or saturated, and its start
      // lost the latent fit (12x the loss on the tiny model's maps).
      s.pixel_param = PixelParam::kDirect;
      s.lr = o.refine_lr;
      s.stop = FixedSteps(o.refine_iterations);
      break;
    default:  // refinement: the public stages' plain Adam on the maps
      s.name = stage::kRefine;
      s.pixel_param = PixelParam::kDirect;
      s.optimizer = OptimizerMode::kAdam;
      s.lr = o.refine_lr;
      s.quantise_8bit = o.public_mode;
      s.stop = FixedSteps(o.refine_iterations);
      break;
  }
  s.loss.pixel_priors = s.pixel_param == PixelParam::kBounded;
  s.loss.black_leak = s.loss.pixel_priors ? kBlackLeak : 0;
  return s;
}

std::string Join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

const char* KindName(StageKind k) {
  switch (k) {
    case StageKind::kTrial:
      return "trial";
    case StageKind::kPolish:
      return "polish";
    case StageKind::kRefine:
      return "refine";
    case StageKind::kMainFit:
      break;
  }
  return "main";
}

const char* WinnerName(TrialWinner w) {
  switch (w) {
    case TrialWinner::kLowestTotalContinues:
      return "lowest total continues";
    case TrialWinner::kLastMseRestarts:
      return "lowest last MSE restarts fresh";
    case TrialWinner::kNone:
      break;
  }
  return "";
}

// What a validated fit does on a plateau, and which iterate it returns.
std::string PlateauText(const StopRule& s) {
  if (s.plateau_halvings <= 0) return "best returned";
  return "then " + std::to_string(s.plateau_halvings) +
         " x from the best at half the rate, waiting at least " +
         std::to_string(s.halving_patience) + "; " +
         (s.last_after_halvings ? "last" : "best") + " returned";
}

std::string StopText(const StopRule& s) {
  char buf[300];
  if (s.adaptive && s.validation_views > 0)
    std::snprintf(buf, sizeof(buf),
                  "adaptive %d..%d steps (on %d validation view(s): no gain "
                  "> %g for %g x the steps to the last, at least %d; %s; "
                  "planned %d)",
                  s.min_steps, s.max_steps, s.validation_views, s.rel_tolerance,
                  s.patience, s.window, PlateauText(s).c_str(),
                  s.expected_steps);
  else if (s.adaptive)
    std::snprintf(buf, sizeof(buf),
                  "adaptive %d..%d steps (stalls < %g over %d same-phase "
                  "steps; planned %d)",
                  s.min_steps, s.max_steps, s.rel_tolerance, s.window,
                  s.expected_steps);
  else
    std::snprintf(buf, sizeof(buf), "%d steps", s.max_steps);
  return buf;
}

// "lr 0.1", or with a decay "lr 0.2 cosine to 0.01"; latent stages add
// their phase schedule.
std::string RateText(const PlanStage& s) {
  char buf[96];
  if (s.lr_decay == LrDecay::kCosine)
    std::snprintf(buf, sizeof(buf), "lr %g cosine to %g", s.lr,
                  s.lr * s.lr_final);
  else
    std::snprintf(buf, sizeof(buf), "lr %g", s.lr);
  std::string out = buf;
  if (s.warmup_steps > 0)
    out += " (warm-up " + std::to_string(s.warmup_steps) + ")";
  if (s.variables == WorkKind::kLatent)
    out += std::string(" ") + ScheduleName(s.schedule);
  return out;
}

std::string LossText(const StageLoss& l) {
  std::string s = "mse";
  if (l.vgg) {
    char buf[64];
    std::snprintf(
        buf, sizeof(buf), "+%g*vgg(%s views)", l.vgg_weight,
        l.vgg_views > 0 ? std::to_string(l.vgg_views).c_str() : "all");
    s += buf;
  }
  if (l.pixel_priors) s += "+priors";
  return s;
}

}  // namespace

double PlanStage::Work(int working) const {
  const double scale = working > 0 ? double(resolution) / working : 1.0;
  return double(stop.expected_steps) * batch() * scale * scale;
}

int ReconstructionPlan::final_resolution() const {
  int r = working_resolution;
  for (const auto& s : stages) r = std::max(r, s.resolution);
  return r;
}

std::vector<int> RefineResolutions(const std::vector<int>& requested,
                                   int output, int working,
                                   int photo_resolution) {
  std::vector<int> out;
  if (requested.size() == 1 && requested[0] == 0) return out;
  if (!requested.empty()) {
    int previous = working;
    for (int r : requested)
      if (r > previous) out.push_back(previous = r);
    return out;
  }
  const int cap = output > 0
                      ? output
                      : std::min(photo_resolution, kMaxDefaultRefineResolution);
  for (int r = 2 * working; working > 0 && r <= cap; r *= 2) out.push_back(r);
  return out;
}

PlanFacts PlanFactsOf(const Model* model) {
  PlanFacts f;
  f.has_generator = model && model->generator;
  if (f.has_generator)
    f.generator_resolution = model->generator->architecture().resolution;
  f.has_vgg = model && model->vgg;
  f.has_specular_files = model && model->has_specular_start();
  return f;
}

StatusOr<ReconstructionPlan> BuildPlan(const ReconstructOptions& o,
                                       const PlanFacts& f) {
  ReconstructionPlan plan;
  plan.method = o.method;
  plan.init = o.init;
  plan.target_filter =
      o.public_mode ? ResampleFilter::kLanczos4Uint8 : ResampleFilter::kArea;
  if (o.method == Method::kMaterialGan) {
    if (!f.has_generator)
      return FailedPreconditionError(
          "method materialgan needs a model (--model DIR with "
          "materialgan.pth); use method perpixel to run without one");
    plan.working_resolution = f.generator_resolution;
    const auto& table = StartSelections();
    auto sel =
        std::find_if(table.begin(), table.end(),
                     [&](const StartSelection& s) { return s.mode == o.init; });
    plan.builder = sel->builder;
    if (!f.highlights && !sel->without_highlights.empty()) {
      plan.notes.push_back("no flash highlight in the photos: " +
                           Join(sel->without_highlights, "+") +
                           " start only, no trials");
      plan.stages.push_back(
          LatentStage(o, f, StageKind::kMainFit, sel->without_highlights));
    } else {
      if (!sel->trial_starts.empty()) {
        PlanStage trial =
            LatentStage(o, f, StageKind::kTrial, sel->trial_starts);
        trial.winner = sel->winner;
        plan.stages.push_back(trial);
      }
      plan.stages.push_back(
          LatentStage(o, f, StageKind::kMainFit, sel->main_starts));
    }
    SplitValidation(o, f, plan.stages.back(), plan.notes);
    if (!plan.stages.back().loss.vgg)
      plan.notes.push_back(
          f.has_vgg ? "VGG weight 0: MSE only"
                    : "no VGG-19 weights in the model directory: MSE only");
  } else {
    plan.builder = "perpixel";
    plan.working_resolution = o.working_resolution;
    plan.stages.push_back(
        PixelStage(o, StageKind::kMainFit,
                   o.init == InitMode::kRandom ? "random" : "const",
                   o.working_resolution));
  }
  const int working = plan.working_resolution;
  if (o.refine_at_working)
    plan.stages.push_back(
        PixelStage(o, StageKind::kPolish, kPrevious, working));
  for (int r : RefineResolutions(o.refine_resolutions, o.output_resolution,
                                 working, f.photo_resolution))
    plan.stages.push_back(PixelStage(o, StageKind::kRefine, kPrevious, r));
  return plan;
}

std::vector<StageWork> PlanWork(const ReconstructionPlan& plan) {
  std::vector<StageWork> out;
  for (const auto& s : plan.stages)
    out.push_back({s.name, s.variables, s.resolution, s.batch(),
                   s.stop.expected_steps, s.Work(plan.working_resolution)});
  return out;
}

double EstimateSeconds(const ReconstructionPlan& plan, double latent_unit_s,
                       double pixel_unit_s) {
  double s = 0;
  for (const auto& w : PlanWork(plan))
    s += w.units * (w.kind == WorkKind::kLatent ? latent_unit_s : pixel_unit_s);
  return s;
}

std::string ReconstructionPlan::ToJson() const {
  std::string stages_json = "[";
  for (const auto& s : stages) {
    JsonObject st, stop, loss;
    stop.Add("max_steps", s.stop.max_steps)
        .Add("adaptive", s.stop.adaptive)
        .Add("expected_steps", s.stop.expected_steps);
    if (s.stop.adaptive)
      stop.Add("min_steps", s.stop.min_steps)
          .Add("rel_tolerance", s.stop.rel_tolerance)
          .Add("window", s.stop.window)
          .Add("validation_views", s.stop.validation_views)
          .Add("patience", s.stop.patience)
          .Add("plateau_halvings", s.stop.plateau_halvings)
          .Add("halving_patience", s.stop.halving_patience)
          .Add("last_after_halvings", s.stop.last_after_halvings);
    loss.Add("terms", LossText(s.loss))
        .Add("vgg_weight", s.loss.vgg_weight)
        .Add("vgg_views", s.loss.vgg_views);
    st.Add("kind", KindName(s.kind))
        .Add("name", s.name)
        .Add("variables",
             s.variables == WorkKind::kLatent ? "latent" : "pixels")
        .Add("starts", Join(s.starts, "+"))
        .Add("resolution", s.resolution)
        .Add("optimizer", OptimizerName(s.optimizer))
        .Add("lr", s.lr)
        .Add("adam_beta1", s.adam_beta1)
        .Add("lr_decay", LrDecayName(s.lr_decay))
        .Add("lr_final", s.lr * s.lr_final)
        .Add("warmup_steps", s.warmup_steps)
        .Raw("loss", loss.str())
        .Raw("stop", stop.str())
        .Add("work", s.Work(working_resolution));
    if (s.variables == WorkKind::kLatent)
      st.Add("schedule", ScheduleName(s.schedule))
          .Add("noise_lr_scale", s.noise_lr_scale);
    if (s.kind == StageKind::kTrial) st.Add("winner", WinnerName(s.winner));
    stages_json += (stages_json.size() > 1 ? "," : "") + st.str();
  }
  std::string notes_json = "[";
  for (const auto& n : notes)
    notes_json += (notes_json.size() > 1 ? "," : "") + JsonObject::Quote(n);
  JsonObject j;
  j.Add("builder", builder)
      .Add("method", MethodName(method))
      .Add("init", InitModeName(init))
      .Add("working_resolution", working_resolution)
      .Add("targets",
           target_filter == ResampleFilter::kArea ? "area" : "lanczos4 8-bit")
      .Raw("stages", stages_json + "]")
      .Raw("notes", notes_json + "]")
      .Add("estimated_seconds_prior", EstimateSeconds(*this));
  return j.str();
}

std::string ReconstructionPlan::ToText() const {
  std::string out;
  char buf[512];
  std::snprintf(
      buf, sizeof(buf),
      "plan %s: method %s, init %s, working %dx%d, targets %s\n",
      builder.c_str(), MethodName(method), InitModeName(init),
      working_resolution, working_resolution,
      target_filter == ResampleFilter::kArea ? "area" : "lanczos4 8-bit");
  out += buf;
  for (size_t i = 0; i < stages.size(); ++i) {
    const auto& s = stages[i];
    std::snprintf(buf, sizeof(buf),
                  "%zu. %-8s %-6s starts %-13s %4d^2 %-6s %s, %s, %s%s%s; work "
                  "%.0f\n",
                  i + 1, s.name.c_str(),
                  s.variables == WorkKind::kLatent ? "latent" : "pixels",
                  Join(s.starts, "+").c_str(), s.resolution,
                  OptimizerName(s.optimizer), RateText(s).c_str(),
                  LossText(s.loss).c_str(), StopText(s.stop).c_str(),
                  s.kind == StageKind::kTrial ? "; winner: " : "",
                  WinnerName(s.winner), s.Work(working_resolution));
    out += buf;
  }
  for (const auto& n : notes) out += "note: " + n + "\n";
  double latent = 0, pixels = 0;
  for (const auto& w : PlanWork(*this))
    (w.kind == WorkKind::kLatent ? latent : pixels) += w.units;
  std::snprintf(buf, sizeof(buf),
                "estimated cost: %.0f latent + %.0f per-pixel units "
                "(steps of one start at %d^2), ~%.0f s at CPU priors of "
                "%g s / %g s per unit\n",
                latent, pixels, working_resolution, EstimateSeconds(*this),
                kLatentUnitPriorS, kPixelUnitPriorS);
  out += buf;
  return out;
}

}  // namespace mg
