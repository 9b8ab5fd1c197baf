// Bytes of photos that submissions decode at once, server-wide. Each
// upload's decode check (server/api/service_impl.cc) holds its capture's
// decode peak (server/jobs/admission.h, DecodeBytes) while it runs, so
// concurrent uploads of large photos wait their turn here instead of
// exhausting the process's memory together.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>

#include "core/engine/status.h"

namespace mg::server {

class DecodeGate {
 public:
  // budget_bytes 0: no limit.
  DecodeGate(int64_t budget_bytes, std::chrono::milliseconds max_wait)
      : budget_(budget_bytes), max_wait_(max_wait) {}

  // Frees its bytes when destroyed.
  class Hold {
   public:
    Hold(DecodeGate* gate, int64_t bytes) : gate_(gate), bytes_(bytes) {}
    ~Hold() { gate_->Release(bytes_); }
    Hold(const Hold&) = delete;
    Hold& operator=(const Hold&) = delete;

   private:
    DecodeGate* gate_;
    int64_t bytes_;
  };

  // Waits until `bytes` fit beside the decodes in progress; one alone always
  // fits (admission priced it against a job's memory first).
  // RESOURCE_EXHAUSTED DECODES_BUSY after max_wait; CANCELLED once
  // `cancelled()` (polled while waiting) is true.
  StatusOr<std::unique_ptr<Hold>> Acquire(
      int64_t bytes, const std::function<bool()>& cancelled);
  int64_t in_use() const;

 private:
  void Release(int64_t bytes);

  const int64_t budget_;
  const std::chrono::milliseconds max_wait_;
  mutable std::mutex mu_;
  std::condition_variable freed_;
  int64_t in_use_ = 0;
};

}  // namespace mg::server
