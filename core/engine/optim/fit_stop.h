// Adaptive stopping that compares like with like: each phase's loss only
// with the same phase's earlier losses (the W+ and noise phases weigh the
// VGG layers differently, so their totals are not comparable).
#pragma once

#include <vector>

#include "core/engine/optim/fit_loop.h"

namespace mg {

class PhaseStallTest {
 public:
  // A phase has stalled when its best loss over its last `window` steps is
  // less than rel_tolerance x |loss| below its loss `window` steps before.
  PhaseStallTest(int window, double rel_tolerance);

  // Adds the batch's summed loss of one step of `phase`.
  void Add(Phase phase, double total);
  // True when every phase seen so far has stalled at its latest step.
  bool AllStalled() const;

 private:
  static constexpr int kPhases = 4;  // Phase's values
  int window_;
  double rel_tolerance_;
  std::vector<double> losses_[kPhases];
  bool stalled_[kPhases] = {};
};

}  // namespace mg
