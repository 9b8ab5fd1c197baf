// Exponential backoff with full jitter for the calls mgclient retries itself
// (a broken watch, a submit under its idempotency key); the unary calls use
// gRPC's retry policy (client/connection.cc).
#pragma once

#include <grpcpp/support/status.h>

namespace mg::client {

class Backoff {
 public:
  // Waits up to initial_s, then twice as long each time up to max_s.
  Backoff(int attempts = 5, double initial_s = 0.5, double max_s = 5)
      : attempts_left_(attempts),
        initial_s_(initial_s),
        max_s_(max_s),
        next_s_(initial_s) {}
  // Sleeps before another try of a call that ended with `status` (at least
  // its RetryInfo delay); false when the status is not worth retrying (not
  // UNAVAILABLE and without RetryInfo) or the attempts are spent.
  bool Retry(const grpc::Status& status);
  // The call made progress: later failures start from the shortest wait.
  void Reset() { next_s_ = initial_s_; }

 private:
  int attempts_left_;
  double initial_s_, max_s_, next_s_;
};

}  // namespace mg::client
