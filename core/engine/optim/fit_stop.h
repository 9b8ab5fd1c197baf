// Adaptive stopping that compares like with like: each phase's loss only
// with the same phase's earlier losses (the W+ and noise phases weigh the
// VGG layers differently, so their totals are not comparable).
#pragma once

#include <limits>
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

// Stops on views split off the fitted ones (validation_views.h), whose
// error no fitted loss can lower by overfitting: the fit has converged when
// its validation error has not improved by rel_tolerance for `patience` x
// the steps it took to get there (at least min_patience steps). Stopping
// at most (1 + patience) x the steps of the last real gain bounds the time
// spent after it; the loop then returns the best iterate by this score.
class ValidationStop {
 public:
  ValidationStop(double rel_tolerance, double patience, int min_patience);

  // Adds the score of the variables step `iteration` (1-based) evaluated;
  // true when it is the lowest so far.
  bool Add(int iteration, double score);
  bool Converged(int iteration) const;
  // Waits again from `iteration` as if the fit started there (after the
  // loop halved its rate), with `min_patience` steps of least patience;
  // only gains below the best so far count.
  void Restart(int iteration, int min_patience);

 private:
  double rel_tolerance_, patience_;
  int min_patience_;
  double best_ = std::numeric_limits<double>::infinity();
  double gain_ = std::numeric_limits<double>::infinity();  // at the last gain
  int gain_iteration_ = 0;
  int restart_iteration_ = 0;
};

}  // namespace mg
