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

}  // namespace mg
