// Job duration estimates. Each finished run of a configuration (the job's
// options less the seed) leaves a profile: its stages in order with their
// durations. A job whose configuration has run before is estimated from that
// profile, at submission and at every event of its run; other jobs from
// planned steps times a step time learned per method and resolution (CPU
// priors until a step has been seen).
#pragma once

#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "materialgan/v1/materialgan.pb.h"

namespace mg::server {

namespace pb = ::materialgan::v1;

// One stage of a run as the progress events show it: "optimise" of start
// "mean" at 256^2 is another stage than "optimise" of "specular".
struct StageTiming {
  std::string stage, start;
  int resolution = 0;
  int steps = 0;  // the stage's last iteration (0: no steps)
  double seconds = 0;
};
using RunProfile = std::vector<StageTiming>;

// Where a run is now: stage number `index` of its timeline, `elapsed`
// seconds into it, at `iteration` of `budget` steps.
struct RunPosition {
  size_t index = 0;
  StageTiming stage;  // seconds: elapsed in the stage so far
  int iteration = 0, budget = 0;
};

class EtaEstimator {
 public:
  // A step of `method` at `resolution` took `seconds`.
  void ObserveStep(pb::Method method, int resolution, double seconds);
  // A run of `options` completed with these stages, in order.
  void ObserveRun(const pb::JobOptions& options, const RunProfile& profile);

  double EstimateJobSeconds(const pb::JobOptions& options) const;
  // Seconds left of a run of `options` at `position`, when a profile of the
  // configuration covers that stage.
  std::optional<double> EstimateRemaining(const pb::JobOptions& options,
                                          const RunPosition& position) const;

  // The profile key: every option that changes the work, not the seed.
  static std::string ConfigurationKey(const pb::JobOptions& options);

 private:
  double StepSeconds256(pb::Method method) const;  // per step at 256^2
  double PlannedSeconds(const pb::JobOptions& options) const;

  mutable std::mutex mu_;
  // Exponential moving averages normalised to a 256^2 step; < 0 = no data.
  double gan_step_256_ = -1, pixel_step_256_ = -1;
  std::map<std::string, RunProfile> profiles_;  // by ConfigurationKey
};

}  // namespace mg::server
