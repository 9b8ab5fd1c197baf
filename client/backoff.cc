#include "client/backoff.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <random>
#include <thread>

#include "client/error_details.h"

namespace mg::client {

bool Backoff::Retry(const grpc::Status& status) {
  // A server's RetryInfo says the call may succeed later (a full queue) and
  // how long to wait at least.
  const std::optional<double> hint = ErrorDetailsOf(status).retry_delay_s;
  if (status.error_code() != grpc::StatusCode::UNAVAILABLE && !hint) {
    return false;
  }
  if (--attempts_left_ <= 0) return false;
  static thread_local std::mt19937 rng{std::random_device{}()};
  const double jitter_s = std::uniform_real_distribution<>(0, next_s_)(rng);
  const double wait_s = std::max(jitter_s, hint.value_or(0));
  next_s_ = std::min(max_s_, next_s_ * 2);
  std::this_thread::sleep_for(std::chrono::duration<double>(wait_s));
  return true;
}

}  // namespace mg::client
