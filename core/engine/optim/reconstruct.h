// Engine entry point: capture (+ model) -> SVBRDF maps. mgrecon, the server's
// workers and mgbench all call Reconstruct.
#pragma once

#include <torch/types.h>

#include <functional>
#include <string>
#include <vector>

#include "core/engine/capture.h"
#include "core/engine/model.h"
#include "core/engine/progress.h"
#include "core/engine/status.h"

namespace mg {

enum class Method { kMaterialGan, kPerPixel };
// Start selection: adaptive (project default), paper (both to the end),
// public (80-iteration trials, winner from scratch), or one fixed start.
enum class InitMode { kAdaptive, kPaper, kPublic, kMean, kSpecular,
                      kRandom, kConst };
enum class OptimizerMode { kAdam, kPublicFreshAdam };
enum class PhaseSchedule { kAlternate, kSequential, kJoint };

struct ReconstructOptions {
  Method method = Method::kMaterialGan;
  InitMode init = InitMode::kAdaptive;
  OptimizerMode optimizer = OptimizerMode::kAdam;
  PhaseSchedule schedule = PhaseSchedule::kAlternate;
  int phase_steps = 10;          // K of strategy 3
  int iterations = 0;            // main-run steps per start; 0 = adaptive
  int min_iterations = 100;      // adaptive stopping
  int max_iterations = 1000;
  double rel_tolerance = 1e-3;   // over `window` iterations
  int window = 50;
  double time_budget_s = 0;      // 0 = none
  double lr = 0.02;
  double vgg_weight = 0.1;       // lambda; VGG term dropped without weights
  std::vector<double> vgg_layer_weights_w = {1 / 14., 1 / 14., 4 / 14., 8 / 14.};
  std::vector<double> vgg_layer_weights_n = {8 / 19., 8 / 19., 2 / 19., 1 / 19.};
  int vgg_views = 0;             // views per step for VGG (0 = all)
  int trial_iterations = 80;     // public/adaptive trials
  int working_resolution = 256;  // per-pixel working size; generator's own
  std::vector<int> refine_resolutions;  // e.g. {512, 1024}
  int refine_iterations = 20;
  double refine_lr = 0.01;
  bool refine_at_working = false;  // per-pixel polish of the decoded maps
  // Per-pixel priors (project mode only): pull normals towards flat and
  // penalise total variation, so ill-posed pixels follow their neighbours.
  double pixel_normal_prior = 0.1;
  double pixel_smoothness = 1e-2;
  double pixel_lr = 0.05;        // per-pixel method (public: 0.01)
  bool optimize_light = false;
  double grad_clip = 0;          // 0 = off (global norm per group)
  int max_nonfinite_retries = 8;
  int holdout = 0;               // last K views left out, reported
  uint64_t seed = 0;
  bool public_mode = false;      // 8-bit hand-offs / Lanczos as public code
  std::string cache_dir;         // derived specular start cache
  std::string checkpoint_path;   // resume state (read and written)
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

struct LossRecord {
  std::string stage, start, phase;
  int resolution = 0, iteration = 0;
  double mse = 0, vgg = 0, total = 0, seconds = 0;
};

struct StageMaps {
  int resolution = 0;
  torch::Tensor maps;  // [1,9,R,R] encoded, clamped as saved
};

struct ReconstructResult {
  torch::Tensor maps;              // final [1,9,R,R]
  std::vector<StageMaps> stages;   // one per resolution, ascending
  torch::Tensor renders;           // [N,3,R,R] re-renders of the inputs
  std::vector<LossRecord> history;
  std::string start;               // chosen initialisation
  int iterations = 0;              // main-run steps of the chosen start
  int trial_iterations = 0;
  double seconds = 0;
  double final_mse = 0, final_vgg = 0, final_total = 0;
  int nonfinite_events = 0;
  double heldout_rmse = -1;        // when holdout > 0
  std::string summary_json;        // everything above plus options, manifest
};

StatusOr<ReconstructResult> Reconstruct(const Capture& capture,
                                        const Model* model,
                                        const ReconstructOptions& options,
                                        ProgressSink* progress,
                                        CancelToken* cancel);

}  // namespace mg
