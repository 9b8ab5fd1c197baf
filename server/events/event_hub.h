// Per-job event history with fan-out to watchers. Publishing never waits on
// a watcher: each subscription has its own bounded queue, and a watcher too
// slow to keep up loses old PROGRESS events (never state changes).
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "materialgan/v1/materialgan.pb.h"
#include "server/events/event_archive.h"

namespace mg::server {

namespace pb = ::materialgan::v1;

class Subscription {
 public:
  enum class Result { kEvent, kTimeout, kEnd };
  // The next event (history first, then live). kEnd after the job's
  // terminal event has been delivered.
  Result Next(pb::JobEvent* event, std::chrono::milliseconds timeout);
  int64_t dropped() const;

 private:
  friend class EventHub;
  void Push(const pb::JobEvent& event);  // called with the hub's lock free
  void Close();

  static constexpr size_t kCapacity = 8192;  // > history bound
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<pb::JobEvent> queue_;
  bool closed_ = false;
  int64_t dropped_ = 0;
};

class EventHub {
 public:
  // Stamps seq and time, appends to the job's history and fans out. A
  // terminal STATE event closes the job's stream.
  void Publish(const std::string& job_id, pb::JobEvent event);
  // Subscribes to a job the hub knows; null when it has no history (the
  // caller then answers from the job store).
  std::shared_ptr<Subscription> Subscribe(const std::string& job_id);
  // Drops a job's history (deletion, retention).
  void Forget(const std::string& job_id);
  // Also hands every published event, stamped, to `sink` (the shared
  // store's event log, server/events/event_log.h). Set before publishing.
  using Sink = std::function<void(const std::string&, const pb::JobEvent&)>;
  void SetSink(Sink sink) { sink_ = std::move(sink); }
  // With an archive, a finished job's history moves from memory to disk
  // once its stream ends, and Subscribe replays it from there. Set before
  // publishing.
  void SetArchive(const EventArchive* archive) { archive_ = archive; }

 private:
  // History bound: every non-PROGRESS event plus the newest PROGRESS ones.
  static constexpr size_t kMaxHistory = 4096;
  struct Stream {
    std::deque<pb::JobEvent> history;
    std::vector<std::weak_ptr<Subscription>> watchers;
    int64_t next_seq = 1;
    bool closed = false;
  };
  // A closed subscription with the archived history; null without one.
  std::shared_ptr<Subscription> Replay(const std::string& job_id) const;

  mutable std::mutex mu_;
  std::map<std::string, Stream> streams_;
  Sink sink_;
  const EventArchive* archive_ = nullptr;
  std::set<std::string> archived_;  // ended and evicted: nothing follows
};

bool IsTerminal(pb::JobState state);

}  // namespace mg::server
