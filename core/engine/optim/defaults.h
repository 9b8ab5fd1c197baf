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
  // Adaptive stopping on the training loss (the per-pixel method, and a
  // latent fit with too few views to spare a validation view): at least
  // min, at most max steps; stop when a phase's best loss over its last
  // `window` steps improved by less than rel_tolerance of the loss `window`
  // same-phase steps before.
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
};

// The adaptive latent fit's stop on views split off the fitted ones
// (fit_stop.h ValidationStop), which replaces the training-loss rule where
// the capture can spare them: stop when the validation score has not
// improved by rel_tolerance for `patience` x the steps up to its last such
// gain (at least least_patience steps), after at least min_steps, then
// halve (below). Measured at full budgets on the eight quick scenes
// (docs/benchmarks.md, "Issue 23's targets"): it returned lower held-out
// error than public's final on 7 of 8 in 0.10-0.17 of public's steps, where
// the training-loss rule ran five of them to its 1000-step cap.
struct ValidationStopDefaults {
  int views;
  int min_steps;
  double rel_tolerance;
  double patience;
  int least_patience;
  // On its first plateau the fit goes back to its best iterate at half the
  // rate, waits again with the shorter least patience, and returns its last
  // iterate: a step of half the rate is half as noisy, and selecting the
  // best of many noisy steps picked a worse one on normals (0.0812 against
  // 0.0774 returned). Against no halving it cut the 24 targets' misses from
  // 5 to 3 and the manifold scenes' error by 8-15 %; two or three halvings,
  // least patience 5 or 20 missed as many or more.
  int halvings;
  int halving_patience;
  bool last_after_halvings;
  int expected_steps;  // planned for ETAs (measured: 80-193, median 160)
  // The noise group's rate relative to lr in such a fit. Of issue 23's 24
  // targets 10x missed 5, 5x 10, 3x 9, 2x 8 (metallic and normals ran to
  // the cap), 1x 13. Only with this stop: its best iterate bounds the
  // overshoot, while a fixed 150-step fit on the tiny test model at 10x
  // ended with worse maps than its start, so other fits keep 1x.
  double noise_lr_scale;
};
inline constexpr ValidationStopDefaults kValidationStop = {
    1, 40, 0.01, 0.25, 30, 1, 10, true, 160, 10,
};

// Persistent Adam at lr 0.1 with momentum decay 0.5: on eight quick-matrix
// scenes it reached the public schedule's final held-out error in 15-30 of
// that schedule's 108 steps; torch's 0.9 took 20-90, lr 0.02 75 or never
// (docs/benchmarks.md, "Choosing the default" and "Third round"). The start
// race is 30 steps since issue 23 (was 80: the race had been a third of
// the job on the scenes with a highlight).
inline constexpr ScheduleDefaults kAdaptiveDefaults = {
    OptimizerMode::kAdam,
    0.1,
    0.5,
    0,
    30,
    100,
    1000,
    1e-3,
    50,
    400,
    0,
    20,
    0.01,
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
    0.01};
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
    0.01};

// Default output: refine by doublings up to the photos' size, at most this
// unless refinement resolutions are asked for explicitly.
inline constexpr int kMaxDefaultRefineResolution = 1024;

}  // namespace mg
