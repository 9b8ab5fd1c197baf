// The schedules' numbers in one place: the project default (`adaptive`,
// chosen by measurement, docs/benchmarks.md), the public code's and the
// paper's. ReconstructOptions starts from kAdaptiveDefaults; the plan
// builders (plan.cc) and mgrecon --public / mgbench read the others.
#pragma once

#include "core/engine/optim/modes.h"

namespace mg {

struct ScheduleDefaults {
  OptimizerMode optimizer;
  double lr;
  double adam_beta1;     // persistent Adam's momentum decay (latent stages)
  int iterations;        // main-fit steps per start; 0 = adaptive stopping
  int trial_iterations;  // start trials (adaptive, public)
  // Adaptive stopping: at least min, at most max steps; stop when a phase's
  // best loss over its last `window` steps improved by less than
  // rel_tolerance of the loss `window` same-phase steps before.
  int min_iterations, max_iterations;
  double rel_tolerance;
  int window;
  // Steps an adaptive main fit is planned at for ETAs and admission (it
  // ends between min and max).
  int expected_iterations;
  int vgg_views;  // views per step for the VGG term (0 = all)
  // Refinement stages (per-pixel, MSE only, persistent Adam).
  int refine_iterations;
  double refine_lr;
  // Adaptive stopping on views split off the fitted ones (fit_stop.h
  // ValidationStop): how many, and the patience after the last gain as a
  // fraction of the steps up to it. 0 views: the training-loss stall rule.
  int validation_views;
  double validation_patience;
  // The main fit's noise rate relative to lr; 0 = kValidatedNoiseLrScale
  // when it stops on validation views, else 1.
  double noise_lr_scale;
};

// The noise's rate relative to lr in a main fit that stops on validation
// views. Of issue 23's 24 targets on the eight quick scenes at full budgets
// 10x missed 5, 5x 10, 3x 9, 2x 8 (metallic and normals ran to the cap),
// 1x 13 (docs/benchmarks.md). Only with that stop: its best iterate bounds
// the overshoot, while a fixed 150-step fit on the tiny test model ended
// with worse maps than its start.
inline constexpr double kValidatedNoiseLrScale = 10;

// Persistent Adam at lr 0.1 with momentum decay 0.5: on eight quick-matrix
// scenes it reached the public schedule's final held-out error in 15-30 of
// that schedule's 108 steps; torch's 0.9 took 20-90, lr 0.02 75 or never
// (docs/benchmarks.md, "Choosing the default" and "Third round"). At full
// budgets ("Issue 23's targets") a 30-step race, a stop on one validation
// view (no 1 % gain for a quarter of the steps, at least 30, after at least
// 40) and the noise at 10x the rate returned lower held-out error than
// public's on 7 of 8 scenes in 0.09-0.18 of its time; the training-loss
// stall rule ran 5 of them to the 1000-step cap.
inline constexpr ScheduleDefaults kAdaptiveDefaults = {
    OptimizerMode::kAdam,
    0.1,
    0.5,
    0,
    30,
    40,
    1000,
    0.01,
    30,
    125,
    0,
    20,
    0.01,
    1,
    0.25,
    0,
};
// The public code (docs/model-format.md): fresh Adam every step, lr 0.02,
// 1000 steps, 80-step trials, 20 refinement steps at lr 0.01 per stage.
inline constexpr ScheduleDefaults kPublicDefaults = {
    OptimizerMode::kPublicFreshAdam,
    0.02,
    kTorchAdamBeta1,
    1000,
    80,
    0,
    0,
    0,
    0,
    1000,
    0,
    20,
    0.01,
    0,
    0,
    1};
// The paper: 2000 steps at lr 0.01, both starts to the end.
inline constexpr ScheduleDefaults kPaperDefaults = {
    OptimizerMode::kPublicFreshAdam,
    0.01,
    kTorchAdamBeta1,
    2000,
    0,
    0,
    0,
    0,
    0,
    2000,
    0,
    20,
    0.01,
    0,
    0,
    1};

// Default output: refine by doublings up to the photos' size, at most this
// unless refinement resolutions are asked for explicitly.
inline constexpr int kMaxDefaultRefineResolution = 1024;

}  // namespace mg
