// Wall-clock milliseconds since the Unix epoch (job timestamps), and the
// steady clock in nanoseconds (idle timers and quiet spells).
#pragma once

#include <chrono>
#include <cstdint>

namespace mg::server {

inline int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

inline int64_t SteadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace mg::server
