// A log line budget for a refusal anyone can provoke at will (a wrong
// token): without one, a client without a token fills the log and the
// disk. The first line of each window goes out; the rest are counted and
// the next line that goes out says how many were not written.
#pragma once

#include <chrono>
#include <cstdint>
#include <mutex>

namespace mg::server {

class LogBudget {
 public:
  using Clock = std::chrono::steady_clock;
  explicit LogBudget(Clock::duration window) : window_(window) {}

  // Whether this line may be written; if so, *skipped is the number of
  // lines not written since the last one that was.
  bool Take(Clock::time_point now, int64_t* skipped);

 private:
  const Clock::duration window_;
  std::mutex mu_;
  bool started_ = false;
  Clock::time_point window_start_;
  int64_t skipped_ = 0;
};

}  // namespace mg::server
