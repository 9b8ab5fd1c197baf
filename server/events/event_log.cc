#include "server/events/event_log.h"

#include <spdlog/spdlog.h>

namespace mg::server {

EventLog::EventLog(JobStore* store) : store_(store) {
  thread_ = std::thread([this] { Loop(); });
}

EventLog::~EventLog() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
  Flush();
}

void EventLog::Append(const std::string& job_id, const pb::JobEvent& event) {
  std::lock_guard<std::mutex> lock(mu_);
  const bool progress = event.kind() == pb::PROGRESS;
  const auto key = std::make_pair(job_id, event.stage());
  if (progress) {
    auto last = last_progress_.find(key);
    if (last != last_progress_.end()) {
      pending_[last->second].second = event;  // the newer one supersedes it
      return;
    }
    if (pending_.size() >= kMaxPending) return;
    last_progress_[key] = pending_.size();
  } else {
    // Progress after a state change stays after it.
    for (auto it = last_progress_.begin(); it != last_progress_.end();) {
      it = it->first.first == job_id ? last_progress_.erase(it) : ++it;
    }
  }
  pending_.emplace_back(job_id, event);
}

void EventLog::Loop() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!stop_) {
    cv_.wait_for(lock, kFlushInterval, [this] { return stop_; });
    lock.unlock();
    Flush();
    lock.lock();
  }
}

void EventLog::Flush() {
  std::vector<std::pair<std::string, pb::JobEvent>> batch;
  {
    std::lock_guard<std::mutex> lock(mu_);
    batch.swap(pending_);
    last_progress_.clear();
  }
  if (batch.empty()) return;
  if (Status s = store_->AppendEvents(batch); !s.ok()) {
    spdlog::warn("event log: {} event(s) kept for the next try: {}",
                 batch.size(), s.message());
    std::lock_guard<std::mutex> lock(mu_);
    // Older events go first; progress indices of newer ones shift.
    for (auto& [id, index] : last_progress_) index += batch.size();
    batch.insert(batch.end(), pending_.begin(), pending_.end());
    pending_.swap(batch);
  }
}

}  // namespace mg::server
