// A fresh server's first estimates. Before it has run anything, the ETA's
// step times are the plan's CPU priors (core/engine/optim/work_ledger.h),
// several times off any given machine: a fresh server promised the bundled
// sample 12.6 s for a job that took 126 s. So at start-up the server times a
// few optimiser steps of each method it offers on a synthetic capture and
// gives them to the estimator (server/jobs/eta.h), as if a job had run them.
#pragma once

#include "core/engine/model.h"
#include "core/engine/status.h"
#include "server/jobs/eta.h"

namespace mg::server {

struct StepCalibration {
  double perpixel_step_s = -1;     // one step at 256^2; < 0: not timed
  double materialgan_step_s = -1;  // at the generator's size; < 0: no model
  double seconds = 0;              // what the calibration took
};

// Times each method `model` allows (null: per-pixel only) and feeds `eta`.
// An engine error is returned, never thrown; `eta` keeps its priors then.
StatusOr<StepCalibration> CalibrateStepTimes(const Model* model,
                                             EtaEstimator* eta);

}  // namespace mg::server
