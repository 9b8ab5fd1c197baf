#include "client/backoff.h"

#include <algorithm>
#include <chrono>
#include <random>
#include <thread>

namespace mg::client {

bool Backoff::Retry(const grpc::Status& status) {
  if (status.error_code() != grpc::StatusCode::UNAVAILABLE) return false;
  if (--attempts_left_ <= 0) return false;
  static thread_local std::mt19937 rng{std::random_device{}()};
  const double wait_s = std::uniform_real_distribution<>(0, next_s_)(rng);
  next_s_ = std::min(max_s_, next_s_ * 2);
  std::this_thread::sleep_for(std::chrono::duration<double>(wait_s));
  return true;
}

}  // namespace mg::client
