// Wall-clock milliseconds since the Unix epoch (job timestamps).
#pragma once

#include <chrono>
#include <cstdint>

namespace mg::server {

inline int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace mg::server
