#include "server/api/watch_heartbeat.h"

#include <algorithm>
#include <utility>

#include "server/util/clock.h"

namespace mg::server {

WatchHeartbeat::WatchHeartbeat(std::string job_id, double interval_s,
                               int64_t last_seq)
    : job_id_(std::move(job_id)),
      interval_(std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(interval_s))),
      last_seq_(last_seq) {}

void WatchHeartbeat::Sent(int64_t seq) {
  last_seq_ = std::max(last_seq_, seq);
  last_sent_ = Clock::now();
}

bool WatchHeartbeat::BeatIfQuiet(grpc::ServerWriter<pb::JobEvent>* writer) {
  if (Clock::now() - last_sent_ < interval_) return true;
  pb::JobEvent beat;
  beat.set_seq(last_seq_);
  beat.set_job_id(job_id_);
  beat.set_unix_ms(NowUnixMs());
  beat.set_kind(pb::EVENT_KIND_HEARTBEAT);
  last_sent_ = Clock::now();
  return writer->Write(beat);
}

}  // namespace mg::server
