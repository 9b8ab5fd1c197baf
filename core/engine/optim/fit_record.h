// What one finished optimiser step leaves behind: its history rows, its
// progress event (losses, step time, the job's ETA) and, every
// snapshot_every steps, the benchmark snapshot of the best start's maps.
#pragma once

#include <string>
#include <vector>

#include "core/engine/optim/fit_loop.h"

namespace mg {

struct StepRecord {
  Phase phase = Phase::kJoint;
  int iteration = 0;                    // 1-based within the stage
  std::vector<double> mse, vgg, total;  // per start, read from the device
  std::vector<double> validation;       // per start, when scored
  double seconds = 0;
};

// Books the step's work into ctx.work and reports it. Returns the batch's
// summed total loss (for the stop test).
double RecordStep(FitProblem& problem, const FitSettings& settings,
                  const std::vector<std::string>& start_names,
                  const StepRecord& step, FitContext& ctx);

// One ProgressKind::kWarning event of the stage at `iteration`.
void ReportWarning(const FitSettings& settings, int iteration,
                   const std::string& message, FitContext& ctx);

}  // namespace mg
