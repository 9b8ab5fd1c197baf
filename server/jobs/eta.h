// Job duration estimates for the ETA in the first watch event: planned steps
// times a step time learned from finished steps (CPU priors until then).
#pragma once

#include <mutex>

#include "materialgan/v1/materialgan.pb.h"

namespace mg::server {

namespace pb = ::materialgan::v1;

class EtaEstimator {
 public:
  // A step of `method` at `resolution` took `seconds`.
  void ObserveStep(pb::Method method, int resolution, double seconds);
  double EstimateJobSeconds(const pb::JobOptions& options) const;

 private:
  double StepSeconds256(pb::Method method) const;  // per step at 256^2

  mutable std::mutex mu_;
  // Exponential moving averages normalised to a 256^2 step; < 0 = no data.
  double gan_step_256_ = -1, pixel_step_256_ = -1;
};

}  // namespace mg::server
