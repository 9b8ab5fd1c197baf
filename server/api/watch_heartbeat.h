// Heartbeats on a quiet WatchJob stream: proxies and load balancers cut a
// stream that carries nothing for a while (often 30-60 s), and a queued
// job's watch may wait far longer than that for its first step.
#pragma once

#include <grpcpp/support/sync_stream.h>

#include <chrono>
#include <cstdint>
#include <string>

#include "materialgan/v1/materialgan.pb.h"

namespace mg::server {

namespace pb = ::materialgan::v1;

class WatchHeartbeat {
 public:
  // `last_seq`: what the watcher has seen (its after_seq).
  WatchHeartbeat(std::string job_id, double interval_s, int64_t last_seq);

  // An event went out.
  void Sent(int64_t seq);
  // Writes an EVENT_KIND_HEARTBEAT, numbered as the last event so that a
  // watcher resuming after it misses nothing, when nothing went out for the
  // interval. False when the watcher is gone.
  bool BeatIfQuiet(grpc::ServerWriter<pb::JobEvent>* writer);

 private:
  using Clock = std::chrono::steady_clock;
  std::string job_id_;
  Clock::duration interval_;
  int64_t last_seq_;
  Clock::time_point last_sent_ = Clock::now();
};

}  // namespace mg::server
