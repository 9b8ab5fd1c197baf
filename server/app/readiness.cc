#include "server/app/readiness.h"

#include <chrono>
#include <cmath>

namespace mg::server {

Readiness::Readiness(Probes probes, double stall_seconds, double period_seconds,
                     OnChange on_change)
    : probes_(std::move(probes)),
      stall_seconds_(stall_seconds),
      period_seconds_(period_seconds),
      on_change_(std::move(on_change)) {
  if (period_seconds_ > 0) thread_ = std::thread([this] { Loop(); });
}

void Readiness::Stop() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  stop_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

Readiness::Finding Readiness::Probe() const {
  if (Status s = probes_.store(); !s.ok()) {
    return {Verdict::kStoreDown,
            "the job store does not answer: " + s.message()};
  }
  const double quiet = probes_.seconds_since_progress();
  if (quiet > stall_seconds_) {
    return {Verdict::kStalled, "a running job has made no progress for " +
                                   std::to_string(std::lround(quiet)) +
                                   " s (--readiness-stall-seconds " +
                                   std::to_string(std::lround(stall_seconds_)) +
                                   ")"};
  }
  return {};
}

void Readiness::Check() {
  Finding found = Probe();
  {
    std::lock_guard<std::mutex> lock(mu_);
    const bool changed = found.verdict != now_.verdict;
    now_ = found;  // the reason's figures stay current for /readyz
    if (!changed) return;
  }
  on_change_(found.reason);
}

std::string Readiness::reason() const {
  std::lock_guard<std::mutex> lock(mu_);
  return now_.reason;
}

void Readiness::Loop() {
  const auto period = std::chrono::duration<double>(period_seconds_);
  std::unique_lock<std::mutex> lock(mu_);
  while (!stop_cv_.wait_for(lock, period, [this] { return stopping_; })) {
    lock.unlock();
    Check();
    lock.lock();
  }
}

}  // namespace mg::server
