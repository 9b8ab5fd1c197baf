// A reconstruction as data: the ordered stages a job runs, built by a pure
// function of the options and what the capture and model files show. The
// runner (reconstruct.cc), the engine's ETA, the server's queue ETA and cost
// admission, the summary and `mgrecon --dry-run` all read the same plan.
#pragma once

#include <string>
#include <vector>

#include "core/engine/optim/modes.h"
#include "core/engine/optim/pixel_maps.h"
#include "core/engine/optim/work_ledger.h"
#include "core/engine/resample.h"
#include "core/engine/status.h"

namespace mg {

struct Model;
struct ReconstructOptions;

// What the planner needs to know before any step runs.
struct PlanFacts {
  int photos = 0;            // views fitted (the capture's less the holdout)
  int photo_resolution = 0;  // the photos' side; 0 = unknown (no default
                             // refinement is planned)
  bool highlights = true;    // unknown: plan as if (the trials run)
  bool has_generator = false;
  int generator_resolution = 0;
  bool has_vgg = false;
  bool has_specular_files = false;  // latent_const files (else derived)
};

// The facts `model` gives (null: none); the capture's are left unset. The
// engine, the cost model and the server's ETA all start from these.
PlanFacts PlanFactsOf(const Model* model);

enum class StageKind { kTrial, kMainFit, kPolish, kRefine };

// How a trial's result feeds the main fit.
enum class TrialWinner {
  kNone,
  kLowestTotalContinues,  // lowest total loss; it continues where it is
  kLastMseRestarts,       // public: lowest last-step MSE, restarted fresh
};

struct StopRule {
  int max_steps = 0;  // per start; the fixed count when not adaptive
  bool adaptive = false;
  int min_steps = 0;
  double rel_tolerance = 0;
  int window = 0;  // same-phase steps compared (fit_stop.h)
  // Stop on views split off the fitted ones, with this patience
  // (ValidationStop); 0 = on the training loss.
  int validation_views = 0;
  double patience = 0;
  int plateau_halvings = 0;  // FitSettings::plateau_halvings
  int halving_patience = 0;
  bool last_after_halvings = false;
  int expected_steps = 0;  // planned for ETAs and admission
};

struct StageLoss {
  bool vgg = false;  // MSE + vgg_weight x VGG term; else MSE only
  double vgg_weight = 0;
  int vgg_views = 0;  // views through VGG per step (0 = all)
  double black_leak = 0;
  bool pixel_priors = false;  // flat-normal prior + total variation
};

struct PlanStage {
  StageKind kind = StageKind::kMainFit;
  std::string name;                        // stage:: name in events and history
  WorkKind variables = WorkKind::kLatent;  // W+ and noise, or the maps
  // Start names; "winner" = the trial's winner, "previous" = the maps the
  // stage before produced. Several starts run as one batch.
  std::vector<std::string> starts;
  TrialWinner winner = TrialWinner::kNone;  // trials only
  int resolution = 0;
  OptimizerMode optimizer = OptimizerMode::kAdam;
  double lr = 0;
  double adam_beta1 = kTorchAdamBeta1;  // persistent Adam's momentum decay
  LrDecay lr_decay = LrDecay::kConstant;
  double lr_final = 1;  // cosine: fraction of lr at the last planned step
  int warmup_steps = 0;
  double noise_lr_scale = 1;
  PhaseSchedule schedule = PhaseSchedule::kAlternate;  // latent only
  PixelParam pixel_param = PixelParam::kDirect;        // pixels only
  bool quantise_8bit = false;  // public 8-bit hand-off of the maps
  StageLoss loss;
  StopRule stop;

  int batch() const { return static_cast<int>(starts.size()); }
  // Expected units (work_ledger.h): steps x batch x (res / working)^2.
  double Work(int working_resolution) const;
};

struct ReconstructionPlan {
  std::string builder;  // "adaptive", "paper", "public", "single", "perpixel"
  Method method = Method::kMaterialGan;
  InitMode init = InitMode::kAdaptive;
  int working_resolution = 0;
  ResampleFilter target_filter = ResampleFilter::kArea;
  std::vector<PlanStage> stages;
  std::vector<std::string> notes;  // decisions the facts forced

  int final_resolution() const;
  std::string ToJson() const;
  // Human-readable, one line per stage, with the estimated cost.
  std::string ToText() const;
};

// The plan `options` run on a capture and model with `facts`. Errors name
// what is impossible (materialgan without a generator, ...).
StatusOr<ReconstructionPlan> BuildPlan(const ReconstructOptions& options,
                                       const PlanFacts& facts);

// Expected work per stage, for ETAs and admission; stage i of the plan.
struct StageWork {
  std::string name;
  WorkKind kind = WorkKind::kLatent;
  int resolution = 0;
  int batch = 1;
  int steps = 0;  // expected steps per start
  double units = 0;
};
std::vector<StageWork> PlanWork(const ReconstructionPlan& plan);
// Seconds at the given per-unit rates (work_ledger.h priors by default).
double EstimateSeconds(const ReconstructionPlan& plan,
                       double latent_unit_s = kLatentUnitPriorS,
                       double pixel_unit_s = kPixelUnitPriorS);

// Refinement resolutions from `working` on photos of `photo_resolution`:
// the requested ones above working; {0}: none; none requested: doublings
// up to `output` (0: the photos' size, at most kMaxDefaultRefineResolution).
std::vector<int> RefineResolutions(const std::vector<int>& requested,
                                   int output, int working,
                                   int photo_resolution);

}  // namespace mg
