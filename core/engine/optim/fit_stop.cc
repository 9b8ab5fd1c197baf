#include "core/engine/optim/fit_stop.h"

#include <algorithm>
#include <cmath>

namespace mg {

PhaseStallTest::PhaseStallTest(int window, double rel_tolerance)
    : window_(window), rel_tolerance_(rel_tolerance) {}

void PhaseStallTest::Add(Phase phase, double total) {
  auto& l = losses_[static_cast<int>(phase)];
  l.push_back(total);
  const int n = static_cast<int>(l.size());
  if (n <= window_) return;
  const double before = l[n - 1 - window_];
  const double best_recent = *std::min_element(l.end() - window_, l.end());
  stalled_[static_cast<int>(phase)] =
      before - best_recent < rel_tolerance_ * std::abs(before);
}

bool PhaseStallTest::AllStalled() const {
  bool any = false;
  for (int p = 0; p < kPhases; ++p) {
    if (losses_[p].empty()) continue;
    if (!stalled_[p]) return false;
    any = true;
  }
  return any;
}

ValidationStop::ValidationStop(double rel_tolerance, double patience,
                               int min_patience)
    : rel_tolerance_(rel_tolerance),
      patience_(patience),
      min_patience_(min_patience) {}

bool ValidationStop::Add(int iteration, double score) {
  if (score < gain_ * (1 - rel_tolerance_)) {
    gain_ = score;
    gain_iteration_ = iteration;
  }
  if (!(score < best_)) return false;
  best_ = score;
  return true;
}

bool ValidationStop::Converged(int iteration) const {
  if (gain_iteration_ == 0) return false;
  const int wait = std::max(
      min_patience_, static_cast<int>(std::ceil(
                         patience_ * (gain_iteration_ - restart_iteration_))));
  return iteration >= gain_iteration_ + wait;
}

void ValidationStop::Restart(int iteration, int min_patience) {
  min_patience_ = min_patience;
  gain_ = best_;
  gain_iteration_ = restart_iteration_ = iteration;
}

}  // namespace mg
