// Admission of upload streams: how many run at once (in all and per
// tenant, counted from the call's start, not from its header), how many
// declared bytes they may stage together and per tenant, and how long one
// may send no bytes before it is cancelled, so that slow, vanished or
// greedy clients cannot hold the server's threads or disk from the others.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include "core/engine/status.h"
#include "server/util/clock.h"

namespace mg::server {

class UploadGate {
 public:
  struct Limits {
    int max_uploads = 64;
    int tenant_max_uploads = 16;
    int64_t max_staging_bytes = int64_t{4} << 30;
    int64_t tenant_max_staging_bytes = int64_t{1} << 30;
    double idle_timeout_s = 60;
    // The idle clock, in nanoseconds (a test's own; the steady clock else).
    std::function<int64_t()> now_ns = SteadyNowNs;
  };

  // One upload stream; destroying it gives back its slot and bytes.
  class Stream {
   public:
    ~Stream();
    Stream(const Stream&) = delete;
    Stream& operator=(const Stream&) = delete;
    // `bytes` arrived: the idle clock restarts, unless there were none (an
    // empty message keeps nothing alive).
    void Touch(size_t bytes);
    void Received() { received_ = true; }  // all data is in: no idle clock
    bool timed_out() const { return timed_out_; }

   private:
    friend class UploadGate;
    Stream(UploadGate* gate, std::function<void()> cancel);

    UploadGate* gate_;
    std::function<void()> cancel_;
    std::atomic<int64_t> last_touch_ns_;
    std::atomic<bool> timed_out_{false};
    std::atomic<bool> received_{false};
    std::string tenant_;
    int64_t bytes_ = 0;  // set by Reserve
  };

  explicit UploadGate(const Limits& limits);
  ~UploadGate();

  // Takes an upload slot of `tenant` and watches the stream from now on;
  // `cancel` runs once, on the gate's thread, when the stream stays idle
  // past the timeout. RESOURCE_EXHAUSTED naming the limit when no slot is
  // free.
  StatusOr<std::unique_ptr<Stream>> Open(const std::string& tenant,
                                         std::function<void()> cancel);
  // Takes `bytes` of staging for `stream`, within the server's and its
  // tenant's share; RESOURCE_EXHAUSTED naming the limit otherwise.
  Status Reserve(Stream* stream, int64_t bytes);

  const Limits& limits() const { return limits_; }

 private:
  void Release(Stream* stream);
  void WatchLoop();

  const Limits limits_;
  std::mutex mu_;
  std::condition_variable stop_cv_;
  bool stopping_ = false;
  std::set<Stream*> streams_;
  struct TenantUse {
    int uploads = 0;
    int64_t staged_bytes = 0;
  };
  std::map<std::string, TenantUse> tenants_;
  int uploads_ = 0;
  int64_t staged_bytes_ = 0;
  std::thread watcher_;
};

}  // namespace mg::server
