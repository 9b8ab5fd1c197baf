#include "server/events/event_hub.h"

#include <algorithm>

#include "server/util/clock.h"

namespace mg::server {

bool IsTerminal(pb::JobState state) {
  return state == pb::SUCCEEDED || state == pb::FAILED ||
         state == pb::CANCELLED;
}

namespace {
bool IsEnd(const pb::JobEvent& e) {
  return e.kind() == pb::STATE && IsTerminal(e.state());
}
}  // namespace

Subscription::Result Subscription::Next(pb::JobEvent* event,
                                        std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mu_);
  if (!cv_.wait_for(lock, timeout,
                    [this] { return !queue_.empty() || closed_; })) {
    return Result::kTimeout;
  }
  if (queue_.empty()) return Result::kEnd;
  *event = std::move(queue_.front());
  queue_.pop_front();
  return Result::kEvent;
}

int64_t Subscription::dropped() const {
  std::lock_guard<std::mutex> lock(mu_);
  return dropped_;
}

void Subscription::Push(const pb::JobEvent& event) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (queue_.size() >= kCapacity) {
      auto it = std::find_if(
          queue_.begin(), queue_.end(),
          [](const pb::JobEvent& e) { return e.kind() == pb::PROGRESS; });
      if (it != queue_.end()) {
        queue_.erase(it);
        ++dropped_;
      }
      if (event.kind() == pb::PROGRESS && queue_.size() >= kCapacity) {
        ++dropped_;
        return;
      }
    }
    queue_.push_back(event);
  }
  cv_.notify_one();
}

void Subscription::Close() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    closed_ = true;
  }
  cv_.notify_all();
}

void EventHub::Publish(const std::string& job_id, pb::JobEvent event) {
  std::vector<std::shared_ptr<Subscription>> targets;
  std::vector<pb::JobEvent> kept;  // the history to archive at the end
  bool end = IsEnd(event);
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (archived_.count(job_id)) return;
    Stream& s = streams_[job_id];
    if (s.closed) return;  // nothing follows a terminal state
    event.set_seq(s.next_seq++);
    event.set_job_id(job_id);
    event.set_unix_ms(NowUnixMs());
    s.history.push_back(event);
    if (s.history.size() > kMaxHistory) {
      // Keep the first event (it carries the first ETA); drop the oldest
      // PROGRESS after it.
      auto it = std::find_if(
          s.history.begin() + 1, s.history.end(),
          [](const pb::JobEvent& e) { return e.kind() == pb::PROGRESS; });
      if (it != s.history.end()) s.history.erase(it);
    }
    for (auto it = s.watchers.begin(); it != s.watchers.end();) {
      if (auto w = it->lock()) {
        targets.push_back(std::move(w));
        ++it;
      } else {
        it = s.watchers.erase(it);
      }
    }
    if (end) {
      s.closed = true;
      s.watchers.clear();
      if (archive_) {
        for (const pb::JobEvent& e : s.history) {
          if (e.kind() != pb::PROGRESS) kept.push_back(e);
        }
      }
    }
  }
  for (auto& t : targets) {
    t->Push(event);
    if (end) t->Close();
  }
  if (sink_) sink_(job_id, event);
  // Until the archive is on disk, late watchers read the closed stream.
  if (end && archive_ && archive_->Write(job_id, kept).ok()) {
    std::lock_guard<std::mutex> lock(mu_);
    streams_.erase(job_id);
    archived_.insert(job_id);
  }
}

std::shared_ptr<Subscription> EventHub::Subscribe(const std::string& job_id) {
  std::unique_lock<std::mutex> lock(mu_);
  auto it = streams_.find(job_id);
  if (it == streams_.end()) {
    lock.unlock();
    return Replay(job_id);
  }
  auto sub = std::make_shared<Subscription>();
  // History goes in unbounded: a late watcher must see all of it.
  sub->queue_.assign(it->second.history.begin(), it->second.history.end());
  if (it->second.closed) {
    sub->closed_ = true;
  } else {
    it->second.watchers.push_back(sub);
  }
  return sub;
}

std::shared_ptr<Subscription> EventHub::Replay(
    const std::string& job_id) const {
  if (!archive_) return nullptr;
  auto events = archive_->Read(job_id);
  if (!events) return nullptr;
  auto sub = std::make_shared<Subscription>();
  sub->queue_.assign(events->begin(), events->end());
  sub->closed_ = true;
  return sub;
}

void EventHub::Forget(const std::string& job_id) {
  std::vector<std::shared_ptr<Subscription>> targets;
  {
    std::lock_guard<std::mutex> lock(mu_);
    archived_.erase(job_id);
    auto it = streams_.find(job_id);
    if (it == streams_.end()) return;
    for (auto& w : it->second.watchers) {
      if (auto s = w.lock()) targets.push_back(std::move(s));
    }
    streams_.erase(it);
  }
  for (auto& t : targets) t->Close();
}

}  // namespace mg::server
