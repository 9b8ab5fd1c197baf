// Admission of upload streams: how many run at once (in all and per
// tenant), how many declared bytes they may stage together, and how long
// one may stay silent before it is cancelled, so that slow or vanished
// clients cannot hold the server's threads or disk.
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

namespace mg::server {

class UploadGate {
 public:
  struct Limits {
    int max_uploads = 64;
    int tenant_max_uploads = 16;
    int64_t max_staging_bytes = int64_t{4} << 30;
    double idle_timeout_s = 60;
  };

  // One upload stream; destroying it gives back its slot and bytes.
  class Stream {
   public:
    ~Stream();
    Stream(const Stream&) = delete;
    Stream& operator=(const Stream&) = delete;
    void Touch();  // data arrived: the idle clock restarts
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
    std::string tenant_;  // set by Reserve
    int64_t bytes_ = 0;
    bool reserved_ = false;
  };

  explicit UploadGate(const Limits& limits);
  ~UploadGate();

  // Watches a new stream from now on; `cancel` runs once, on the gate's
  // thread, when the stream stays idle past the timeout.
  std::unique_ptr<Stream> Watch(std::function<void()> cancel);
  // Takes a slot of `tenant` and `bytes` of staging for `stream`;
  // RESOURCE_EXHAUSTED naming the limit when none is free.
  Status Reserve(Stream* stream, const std::string& tenant, int64_t bytes);

  const Limits& limits() const { return limits_; }

 private:
  void Release(Stream* stream);
  void WatchLoop();

  const Limits limits_;
  std::mutex mu_;
  std::condition_variable stop_cv_;
  bool stopping_ = false;
  std::set<Stream*> streams_;
  std::map<std::string, int> tenant_uploads_;
  int uploads_ = 0;
  int64_t staged_bytes_ = 0;
  std::thread watcher_;
};

}  // namespace mg::server
