// Job duration estimates. Each finished run of a configuration (the job's
// options less the seed) leaves a profile: its stages in order with their
// durations. A job whose configuration has run before is estimated from that
// profile, at submission and at every event of its run, scaled by the pace
// the run keeps against the profile (a loaded machine runs every stage
// slower). Other jobs are estimated from their reconstruction plan's work
// (core/engine/optim/plan.h) at step times learned per method (the plan's
// CPU priors until a step has been seen).
#pragma once

#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/engine/optim/plan.h"
#include "materialgan/v1/materialgan.pb.h"
#include "server/jobs/admission.h"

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
// seconds into it, at `iteration` of `budget` steps, after `before` seconds
// in the stages before it.
struct RunPosition {
  size_t index = 0;
  StageTiming stage;  // seconds: elapsed in the stage so far
  int iteration = 0, budget = 0;
  double before = 0;
};

class EtaEstimator {
 public:
  // `model`: the server's (null: none), for the plans of unseen jobs.
  explicit EtaEstimator(const Model* model = nullptr);

  // A step of `method` at `resolution` took `seconds`.
  void ObserveStep(pb::Method method, int resolution, double seconds);
  // A run of `options` completed with these stages, in order.
  void ObserveRun(const pb::JobOptions& options, const RunProfile& profile);

  // The whole run of `options` on a capture of `shape` (its photo size sets
  // the default refinement of an unseen configuration; 0: unknown, none).
  double EstimateJobSeconds(const pb::JobOptions& options,
                            const CaptureShape& shape = {}) const;
  // Seconds left of a run of `options` at `position`, when a profile of the
  // configuration covers that stage.
  std::optional<double> EstimateRemaining(const pb::JobOptions& options,
                                          const RunPosition& position) const;

  // The profile key: every option that changes the work, not the seed.
  static std::string ConfigurationKey(const pb::JobOptions& options);

 private:
  double StepSeconds256(pb::Method method) const;  // per step at 256^2
  double PlannedSeconds(const pb::JobOptions& options,
                        const CaptureShape& shape) const;

  PlanFacts model_facts_;  // what the server's model offers a plan
  mutable std::mutex mu_;
  // Exponential moving averages normalised to a 256^2 step; < 0 = no data.
  double gan_step_256_ = -1, pixel_step_256_ = -1;
  struct Learned {
    RunProfile stages;
    int runs = 0;  // runs of this shape seen
  };
  std::map<std::string, Learned> profiles_;  // by ConfigurationKey
};

}  // namespace mg::server
