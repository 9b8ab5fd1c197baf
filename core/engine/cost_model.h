// What a reconstruction will cost before it runs: its peak resident memory
// and its work, from what the capture shows (views, photo size) and the
// stages the options ask for. The server admits jobs by it
// (server/jobs/admission.h); mgcost measures real peaks to check it
// (docs/reliability.md has the figures).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/engine/model.h"
#include "core/engine/optim/reconstruct.h"

namespace mg {

// One optimisation stage as the cost model sees it.
struct CostStage {
  std::string name;     // "optimise", "trial", "refine 1024", ...
  bool latent = false;  // generator + VGG (materialgan) vs. per-pixel maps
  int resolution = 0;
  int batch = 1;      // starts stepped together
  int vgg_views = 0;  // views through VGG per step (0: no VGG term)
  int steps = 0;
};

struct CostInput {
  int64_t views = 0;       // photos in the capture
  int64_t fit_views = 0;   // views fitted (views - holdout)
  int64_t photo_side = 0;  // square photos, pixels
  std::vector<CostStage> stages;
  const stylegan2::Architecture* generator = nullptr;  // latent stages
};

struct CostEstimate {
  int64_t peak_bytes = 0;  // resident memory above an idle server
  std::string peak_stage;  // the stage that sets the peak
  // Of peak_bytes, the peak stage's tensors: what lives on the job's device
  // (a GPU's memory for a CUDA job); photos and the rest stay on the host.
  int64_t fit_bytes = 0;
  // Work in view-pixel steps: sum over stages of steps x batch x fitted
  // views x resolution^2 (what step time grows with).
  double work = 0;
};

CostEstimate EstimateCost(const CostInput& input);

// The stages the plan (core/engine/optim/plan.h) of `options` runs with
// `model` (null for per-pixel) on `fit_views` fitted views of photos of
// `photo_side` (0: unknown, no default refinement). Steps are each stage's
// cap. Empty when no plan can be built (the job then fails before any
// stage runs).
std::vector<CostStage> StagesFor(const ReconstructOptions& options,
                                 const Model* model, int64_t fit_views,
                                 int64_t photo_side);

}  // namespace mg
