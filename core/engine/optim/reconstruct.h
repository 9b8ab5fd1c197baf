// Engine entry point: capture (+ model) -> SVBRDF maps. mgrecon, the server's
// workers and mgbench all call Reconstruct, which builds the job's plan
// (plan.h) and runs it.
#pragma once

#include <torch/types.h>

#include <functional>
#include <string>
#include <vector>

#include "core/engine/capture.h"
#include "core/engine/model.h"
#include "core/engine/optim/defaults.h"
#include "core/engine/optim/fit_loop.h"
#include "core/engine/optim/modes.h"
#include "core/engine/optim/plan.h"
#include "core/engine/progress.h"
#include "core/engine/status.h"

namespace mg {

struct ReconstructOptions {
  // Where the job computes: the model (copied there when it is elsewhere),
  // targets, renderers, variables and Adam state; results come back to
  // the CPU.
  torch::Device device = torch::kCPU;
  // Steps between reads of the losses back to the host
  // (FitSettings::read_every); 0: every step on the CPU, every
  // kDeviceReadEvery (reconstruct.cc) on a GPU.
  int host_read_every = 0;
  Method method = Method::kMaterialGan;
  InitMode init = InitMode::kAdaptive;
  OptimizerMode optimizer = kAdaptiveDefaults.optimizer;
  PhaseSchedule schedule = PhaseSchedule::kAlternate;
  int phase_steps = 10;  // K of strategy 3
  // Main-fit steps per start; 0 = adaptive stopping (fit_stop.h).
  int iterations = kAdaptiveDefaults.iterations;
  int min_iterations = kAdaptiveDefaults.min_iterations;
  int max_iterations = kAdaptiveDefaults.max_iterations;
  double rel_tolerance = kAdaptiveDefaults.rel_tolerance;
  int window = kAdaptiveDefaults.window;  // same-phase steps
  // Adaptive latent fits stop on this many of the fitted views, scored and
  // not fitted until refinement, when enough views remain to fit; 0 = on
  // the training loss as above. The rule's numbers: defaults.h
  // kValidationStop (max_iterations caps it too).
  int validation_views = kValidationStop.views;
  int validation_min_iterations = kValidationStop.min_steps;
  double validation_tolerance = kValidationStop.rel_tolerance;
  double validation_patience = kValidationStop.patience;
  int validation_least_patience = kValidationStop.least_patience;
  int validation_halvings = kValidationStop.halvings;
  int validation_halving_patience = kValidationStop.halving_patience;
  bool validation_last_after_halvings = kValidationStop.last_after_halvings;
  int validation_expected_iterations = kValidationStop.expected_steps;
  int expected_iterations = kAdaptiveDefaults.expected_iterations;
  double time_budget_s = 0;  // 0 = none
  double lr = kAdaptiveDefaults.lr;
  // Persistent Adam's momentum decay in the latent stages (trials and main
  // fit); per-pixel stages keep torch's 0.9.
  double adam_beta1 = kAdaptiveDefaults.adam_beta1;
  // The main latent fit's rate over its planned (max) steps: decay and
  // warm-up measured as levers and not adopted (docs/benchmarks.md,
  // "Choosing the default"); trials and per-pixel stages keep a constant
  // rate. The noise group's rate relative to lr; 0: kValidationStop's when
  // the fit stops on validation views, else 1.
  LrDecay lr_decay = LrDecay::kConstant;
  double lr_final = 1;  // cosine: lr's fraction at the last planned step
  int warmup_steps = 0;
  double noise_lr_scale = 0;
  double vgg_weight = 0.1;  // lambda; VGG term dropped without weights
  std::vector<double> vgg_layer_weights_w = {1 / 14., 1 / 14., 4 / 14.,
                                             8 / 14.};
  std::vector<double> vgg_layer_weights_n = {8 / 19., 8 / 19., 2 / 19.,
                                             1 / 19.};
  int vgg_views = kAdaptiveDefaults.vgg_views;  // per step (0 = all)
  int trial_iterations = kAdaptiveDefaults.trial_iterations;
  int working_resolution = 256;  // per-pixel working size; generator's own
  // Per-pixel refinement stages above the working resolution, e.g. {512,
  // 1024}; {0} = none; empty = doublings up to the photos' size (at most
  // kMaxDefaultRefineResolution), as the public 256 -> 512 -> 1024.
  std::vector<int> refine_resolutions;
  int output_resolution = 0;  // the doublings' end; 0 = the photos' size
  int refine_iterations = kAdaptiveDefaults.refine_iterations;
  double refine_lr = kAdaptiveDefaults.refine_lr;
  bool refine_at_working = false;  // per-pixel polish of the decoded maps
  // Per-pixel priors (project mode only): pull normals towards flat and
  // penalise total variation, so ill-posed pixels follow their neighbours.
  double pixel_normal_prior = 0.1;
  double pixel_smoothness = 1e-2;
  double pixel_lr = 0.05;  // per-pixel method (public: 0.01)
  bool optimize_light = false;
  double grad_clip = 0;  // 0 = off (global norm per group)
  int max_nonfinite_retries = 8;
  int holdout = 0;  // last K views left out, reported
  uint64_t seed = 0;
  // The public code's data handling: Lanczos-4 8-bit targets and map
  // hand-offs, hard black clamp, all views through VGG, its per-pixel init.
  bool public_mode = false;
  std::string cache_dir;        // derived specular start cache
  std::string checkpoint_path;  // resume state (read and written)
  int checkpoint_every = 50;
  // Benchmarks: after every `snapshot_every`-th optimiser step of the job
  // (counted over trials, main runs and refinement; 0 = never), the current
  // maps [1,9,R,R] of the start with the lowest loss, the job's step count
  // and the stage name. Not part of ToJson.
  std::function<void(const torch::Tensor& maps, int iteration,
                     const std::string& stage)>
      snapshot;
  int snapshot_every = 0;

  std::string ToJson() const;
};

struct StageMaps {
  int resolution = 0;
  torch::Tensor maps;  // [1,9,R,R] encoded, clamped as saved
};

struct ReconstructResult {
  torch::Tensor maps;             // final [1,9,R,R]
  std::vector<StageMaps> stages;  // one per resolution, ascending
  torch::Tensor renders;          // [N,3,R,R] re-renders of the inputs
  std::vector<LossRecord> history;
  torch::Tensor light_power;  // [3] the winner's (optimised) light
  ReconstructionPlan plan;    // what ran (its stages, in order)
  std::string start;          // chosen initialisation
  int iterations = 0;         // main-run steps of the chosen start
  int best_iteration = 0;     // the main-run step returned; 0 = the last
  int trial_iterations = 0;
  double seconds = 0;
  double final_mse = 0, final_vgg = 0, final_total = 0;
  int nonfinite_events = 0;
  double heldout_rmse = -1;  // when holdout > 0
  std::string summary_json;  // everything above plus options, manifest
};

// What the planner knows of `capture` (its fitted views, the size of its
// photos, whether its targets at the working size show a highlight) and of
// `model` (null for none).
PlanFacts FactsFor(const Capture& capture, const Model* model,
                   const ReconstructOptions& options);

StatusOr<ReconstructResult> Reconstruct(const Capture& capture,
                                        const Model* model,
                                        const ReconstructOptions& options,
                                        ProgressSink* progress,
                                        CancelToken* cancel);

}  // namespace mg
