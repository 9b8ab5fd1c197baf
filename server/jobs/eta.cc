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
// A profile's stage durations move to a new run's by this weight: the
// latest runs count most (a server's first run of a configuration is slow:
// cold caches and a growing heap), one slow run does not erase the history.
constexpr double kProfileAlpha = 0.7;
// Decoding, validation and writing results, on top of the steps.
constexpr double kJobOverheadS = 3.0;

double AreaFactor(int resolution) {
  double r = resolution > 0 ? resolution : 256;
  return (r * r) / (256.0 * 256.0);
}

bool SameStage(const StageTiming& a, const StageTiming& b) {
  return a.stage == b.stage && a.start == b.start &&
         a.resolution == b.resolution;
}

bool SameShape(const RunProfile& a, const RunProfile& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!SameStage(a[i], b[i])) return false;
  return true;
}
}  // namespace

std::string EtaEstimator::ConfigurationKey(const pb::JobOptions& in) {
  pb::JobOptions o = NormalizeJobOptions(in);
  o.set_seed(0);
  return o.SerializeAsString();
}

void EtaEstimator::ObserveStep(pb::Method method, int resolution,
                               double seconds) {
  if (!(seconds > 0)) return;
  double normalised = seconds / AreaFactor(resolution);
  std::lock_guard<std::mutex> lock(mu_);
  double& avg = method == pb::PERPIXEL ? pixel_step_256_ : gan_step_256_;
  avg = avg < 0 ? normalised : (1 - kAlpha) * avg + kAlpha * normalised;
}

void EtaEstimator::ObserveRun(const pb::JobOptions& options,
                              const RunProfile& profile) {
  if (profile.empty()) return;
  std::lock_guard<std::mutex> lock(mu_);
  RunProfile& known = profiles_[ConfigurationKey(options)];
  if (!SameShape(known, profile)) {  // new, or the plan changed
    known = profile;
    return;
  }
  for (size_t i = 0; i < known.size(); ++i) {
    known[i].seconds = (1 - kProfileAlpha) * known[i].seconds +
                       kProfileAlpha * profile[i].seconds;
    known[i].steps = profile[i].steps;
  }
}

double EtaEstimator::StepSeconds256(pb::Method method) const {
  std::lock_guard<std::mutex> lock(mu_);
  if (method == pb::PERPIXEL) {
    return pixel_step_256_ > 0 ? pixel_step_256_ : kPixelPrior;
  }
  return gan_step_256_ > 0 ? gan_step_256_ : kGanPrior;
}

double EtaEstimator::PlannedSeconds(const pb::JobOptions& in) const {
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

double EtaEstimator::EstimateJobSeconds(const pb::JobOptions& options) const {
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = profiles_.find(ConfigurationKey(options));
    if (it != profiles_.end()) {
      double total = 0;
      for (const StageTiming& s : it->second) total += s.seconds;
      return total;
    }
  }
  return PlannedSeconds(options);
}

std::optional<double> EtaEstimator::EstimateRemaining(
    const pb::JobOptions& options, const RunPosition& at) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = profiles_.find(ConfigurationKey(options));
  if (it == profiles_.end()) return std::nullopt;
  const RunProfile& profile = it->second;
  if (at.index >= profile.size() || !SameStage(profile[at.index], at.stage)) {
    return std::nullopt;  // this run went another way than the last one
  }
  const StageTiming& known = profile[at.index];
  double current;
  if (at.budget > 0 && known.steps > 0) {
    // Steps left at the profile's rate. An adaptive stage stops before its
    // budget: plan for where the last run of it stopped.
    const double per_step = known.seconds / known.steps;
    current =
        per_step * std::max(0, std::min(at.budget, known.steps) - at.iteration);
  } else {
    current = std::max(0.0, known.seconds - at.stage.seconds);
  }
  double later = 0;
  for (size_t i = at.index + 1; i < profile.size(); ++i)
    later += profile[i].seconds;
  return current + later;
}

}  // namespace mg::server
