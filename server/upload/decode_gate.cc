#include "server/upload/decode_gate.h"

#include <string>

#include "server/util/error_reason.h"

namespace mg::server {

namespace {
// How often a waiting upload checks whether its client went away.
constexpr auto kCancelPoll = std::chrono::milliseconds(200);
}  // namespace

StatusOr<std::unique_ptr<DecodeGate::Hold>> DecodeGate::Acquire(
    int64_t bytes, const std::function<bool()>& cancelled) {
  std::unique_lock<std::mutex> lock(mu_);
  const auto give_up = std::chrono::steady_clock::now() + max_wait_;
  auto fits = [&] {
    return budget_ <= 0 || in_use_ == 0 || in_use_ + bytes <= budget_;
  };
  while (!fits()) {
    if (cancelled()) return CancelledError("upload cancelled by client");
    if (std::chrono::steady_clock::now() >= give_up) {
      return Refusal(Reason::kDecodesBusy,
                     "other uploads are decoding " + std::to_string(in_use_) +
                         " bytes of photos, and this one needs " +
                         std::to_string(bytes) + " more than the " +
                         std::to_string(budget_) +
                         " bytes decoded at once (--max-job-memory); retry",
                     LimitMetadata("--max-job-memory", budget_, bytes));
    }
    freed_.wait_for(lock, kCancelPoll);
  }
  in_use_ += bytes;
  return std::make_unique<Hold>(this, bytes);
}

int64_t DecodeGate::in_use() const {
  std::lock_guard<std::mutex> lock(mu_);
  return in_use_;
}

void DecodeGate::Release(int64_t bytes) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    in_use_ -= bytes;
  }
  freed_.notify_all();
}

}  // namespace mg::server
