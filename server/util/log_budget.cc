#include "server/util/log_budget.h"

namespace mg::server {

bool LogBudget::Take(Clock::time_point now, int64_t* skipped) {
  std::lock_guard<std::mutex> lock(mu_);
  if (started_ && now - window_start_ < window_) {
    ++skipped_;
    return false;
  }
  started_ = true;
  window_start_ = now;
  *skipped = skipped_;
  skipped_ = 0;
  return true;
}

}  // namespace mg::server
