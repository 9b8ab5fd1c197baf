// Writes this replica's job events to the shared store in batches, so that
// every replica can serve any job's watchers (MaterialGanService::Watch).
// A batch keeps every state change but only the newest PROGRESS event of
// each stage of a job: the database sees a few progress rows per running
// job per flush, whatever the step rate.
#pragma once

#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "server/store/job_store.h"

namespace mg::server {

class EventLog {
 public:
  explicit EventLog(JobStore* store);
  ~EventLog();  // writes what is pending

  void Append(const std::string& job_id, const pb::JobEvent& event);

 private:
  static constexpr auto kFlushInterval = std::chrono::milliseconds(200);
  // Events held while the database is unreachable; beyond it PROGRESS
  // events are dropped (state changes never are).
  static constexpr size_t kMaxPending = 100000;

  void Loop();
  void Flush();

  JobStore* store_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<std::pair<std::string, pb::JobEvent>> pending_;
  // (job, stage) -> index in pending_ of its newest PROGRESS event.
  std::map<std::pair<std::string, std::string>, size_t> last_progress_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace mg::server
