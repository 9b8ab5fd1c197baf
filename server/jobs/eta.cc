#include "server/jobs/eta.h"

#include <algorithm>

#include "server/jobs/job_options.h"

namespace mg::server {

namespace {
// CPU priors per step at 256^2 (generator + VGG-19 backward vs. rendering).
constexpr double kGanPrior = 0.8, kPixelPrior = 0.02;
// Adaptive budgets end between the engine's min and max; plan for the middle.
constexpr int kAdaptiveSteps = 400;
constexpr double kAlpha = 0.1;  // moving-average weight of a new step
// Decoding, validation and writing results, on top of the steps.
constexpr double kJobOverheadS = 3.0;

double AreaFactor(int resolution) {
  double r = resolution > 0 ? resolution : 256;
  return (r * r) / (256.0 * 256.0);
}
}  // namespace

void EtaEstimator::ObserveStep(pb::Method method, int resolution,
                               double seconds) {
  if (!(seconds > 0)) return;
  double normalised = seconds / AreaFactor(resolution);
  std::lock_guard<std::mutex> lock(mu_);
  double& avg = method == pb::PERPIXEL ? pixel_step_256_ : gan_step_256_;
  avg = avg < 0 ? normalised : (1 - kAlpha) * avg + kAlpha * normalised;
}

double EtaEstimator::StepSeconds256(pb::Method method) const {
  std::lock_guard<std::mutex> lock(mu_);
  if (method == pb::PERPIXEL) {
    return pixel_step_256_ > 0 ? pixel_step_256_ : kPixelPrior;
  }
  return gan_step_256_ > 0 ? gan_step_256_ : kGanPrior;
}

double EtaEstimator::EstimateJobSeconds(const pb::JobOptions& in) const {
  pb::JobOptions o = NormalizeJobOptions(in);
  ReconstructOptions r = ToReconstructOptions(o);
  double steps = o.iterations() > 0 ? o.iterations() : kAdaptiveSteps;
  double seconds;
  if (o.method() == pb::PERPIXEL) {
    seconds =
        steps * StepSeconds256(pb::PERPIXEL) * AreaFactor(r.working_resolution);
  } else {
    // Adaptive and paper modes run two starts (trials first when adaptive).
    bool two_starts = o.init() == pb::ADAPTIVE || o.init() == pb::PAPER ||
                      o.init() == pb::PUBLIC;
    double gan_steps =
        steps * (o.init() == pb::PAPER ? 2 : 1) +
        (two_starts && o.init() != pb::PAPER ? 2.0 * r.trial_iterations : 0.0);
    seconds = gan_steps * StepSeconds256(pb::MATERIALGAN);
  }
  for (int res : r.refine_resolutions) {
    seconds +=
        r.refine_iterations * StepSeconds256(pb::PERPIXEL) * AreaFactor(res);
  }
  if (o.time_budget_s() > 0) seconds = std::min(seconds, o.time_budget_s());
  return seconds + kJobOverheadS;
}

}  // namespace mg::server
