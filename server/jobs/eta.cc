#include "server/jobs/eta.h"

#include <algorithm>

#include "core/engine/optim/work_ledger.h"
#include "server/jobs/job_options.h"

namespace mg::server {

namespace {
constexpr double kAlpha = 0.1;  // moving-average weight of a new step
// The first run of a configuration in a process is slow (cold caches, lazy
// initialisation of decoders and thread pools, a growing heap: its decode
// and write took several times the next run's on the bundled sample), so the
// run after it replaces its profile; later runs blend in.
constexpr int kReplacingRuns = 2;
// A profile's stage durations move to a new run's by this weight: the
// latest runs count most, one slow run does not erase the history.
constexpr double kProfileAlpha = 0.7;
// A run's pace against its profile is trusted as far as the run has covered
// the profile: the profile's own pace counts as if this share of it had been
// run at it, so a short first stage moves the estimate little and a whole
// fit moves it all the way.
constexpr double kPacePriorShare = 0.2;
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

EtaEstimator::EtaEstimator(const Model* model)
    : model_facts_(PlanFactsOf(model)) {}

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
  Learned& known = profiles_[ConfigurationKey(options)];
  if (!SameShape(known.stages, profile)) known.runs = 0;  // the plan changed
  if (known.runs++ < kReplacingRuns) {
    known.stages = profile;
    return;
  }
  for (size_t i = 0; i < profile.size(); ++i) {
    StageTiming& stage = known.stages[i];
    stage.seconds = (1 - kProfileAlpha) * stage.seconds +
                    kProfileAlpha * profile[i].seconds;
    stage.steps = profile[i].steps;
  }
}

double EtaEstimator::StepSeconds256(pb::Method method) const {
  std::lock_guard<std::mutex> lock(mu_);
  if (method == pb::PERPIXEL) {
    return pixel_step_256_ > 0 ? pixel_step_256_ : kPixelUnitPriorS;
  }
  return gan_step_256_ > 0 ? gan_step_256_ : kLatentUnitPriorS;
}

double EtaEstimator::PlannedSeconds(const pb::JobOptions& in,
                                    const CaptureShape& shape) const {
  const pb::JobOptions o = NormalizeJobOptions(in);
  const ReconstructOptions r = ToReconstructOptions(o);
  PlanFacts facts = model_facts_;
  facts.photos =
      static_cast<int>(std::max<int64_t>(1, shape.views - r.holdout));
  facts.photo_resolution = static_cast<int>(shape.photo_side);
  const StatusOr<ReconstructionPlan> plan = BuildPlan(r, facts);
  if (!plan.ok()) return kJobOverheadS;  // the job fails before any step
  // A unit of plan work is a step of one start at the working resolution.
  const double area = AreaFactor(plan->working_resolution);
  double seconds =
      EstimateSeconds(*plan, StepSeconds256(pb::MATERIALGAN) * area,
                      StepSeconds256(pb::PERPIXEL) * area);
  if (o.time_budget_s() > 0) seconds = std::min(seconds, o.time_budget_s());
  return seconds + kJobOverheadS;
}

double EtaEstimator::EstimateJobSeconds(const pb::JobOptions& options,
                                        const CaptureShape& shape) const {
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = profiles_.find(ConfigurationKey(options));
    if (it != profiles_.end()) {
      double total = 0;
      for (const StageTiming& s : it->second.stages) total += s.seconds;
      return total;
    }
  }
  return PlannedSeconds(options, shape);
}

std::optional<double> EtaEstimator::EstimateRemaining(
    const pb::JobOptions& options, const RunPosition& at) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = profiles_.find(ConfigurationKey(options));
  if (it == profiles_.end()) return std::nullopt;
  const RunProfile& profile = it->second.stages;
  if (at.index >= profile.size() || !SameStage(profile[at.index], at.stage)) {
    return std::nullopt;  // this run went another way than the last one
  }
  const StageTiming& known = profile[at.index];
  double total = 0, before = 0, later = 0;
  for (size_t i = 0; i < profile.size(); ++i) {
    total += profile[i].seconds;
    if (i < at.index) before += profile[i].seconds;
    if (i > at.index) later += profile[i].seconds;
  }
  // What the profile expected this run to have done by now, against what it
  // took: the stages before, and the steps of this one done so far.
  const bool stepped = at.budget > 0 && known.steps > 0;
  const double per_step = stepped ? known.seconds / known.steps : 0;
  double expected = before, taken = at.before;
  if (stepped && at.iteration > 0) {
    expected += per_step * std::min(at.iteration, known.steps);
    taken += at.stage.seconds;
  }
  const double prior = kPacePriorShare * total;
  const double pace =
      expected + prior > 0 ? (taken + prior) / (expected + prior) : 1.0;
  double current;
  if (stepped) {
    // Steps left. An adaptive stage stops before its budget: plan for where
    // the last run of it stopped.
    current = pace * per_step *
              std::max(0, std::min(at.budget, known.steps) - at.iteration);
  } else {
    current = std::max(0.0, pace * known.seconds - at.stage.seconds);
  }
  return current + pace * later;
}

}  // namespace mg::server
