// Resume state of one fit: the step count, the step size, every variable
// and each group's Adam moments, written atomically.
#pragma once

#include <string>
#include <vector>

#include "core/engine/optim/adam.h"
#include "core/engine/optim/fit_loop.h"
#include "core/engine/status.h"

namespace mg {

Status SaveFitCheckpoint(const std::string& path, int iteration,
                         const FitProblem& problem,
                         const std::vector<AdamGroup>& adams);

// Restores the variables and Adam state; returns the iteration to resume
// from (0 when there is nothing usable: missing, torn or foreign file).
int LoadFitCheckpoint(const std::string& path, FitProblem& problem,
                      std::vector<AdamGroup>& adams);

// A job's fits share one checkpoint name: the main fit writes `main_path`,
// refinement to `resolution` writes this one beside it.
std::string RefineCheckpointPath(const std::string& main_path, int resolution);
// Removes `main_path` and every refinement checkpoint beside it.
void RemoveFitCheckpoints(const std::string& main_path);

// Detached copies of every variable, and their restoration.
std::vector<torch::Tensor> SnapshotVariables(const FitProblem& problem);
void RestoreVariables(FitProblem& problem,
                      const std::vector<torch::Tensor>& saved);

}  // namespace mg
