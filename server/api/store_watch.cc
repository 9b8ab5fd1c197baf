#include "server/api/store_watch.h"

#include "server/events/event_hub.h"
#include "server/util/clock.h"

namespace mg::server {

namespace {

constexpr int kPage = 500;
constexpr auto kPoll = std::chrono::seconds(1);
// A finished job's log gets its end within a flush; after this long it is
// not coming.
constexpr int64_t kEndGraceMs = 3000;

}  // namespace

StatusOr<bool> StreamStoreEvents(JobStore* store, grpc::ServerContext* ctx,
                                 const std::string& id, int64_t* after_seq,
                                 grpc::ServerWriter<pb::JobEvent>* writer,
                                 WatchHeartbeat* heartbeat, JobRecord* latest) {
  int64_t generation = store->WaitForChange(-1, std::chrono::seconds(0));
  while (true) {
    if (ctx->IsCancelled()) return CancelledError("watcher went away");
    StatusOr<std::vector<pb::JobEvent>> events =
        store->Events(id, *after_seq, kPage);
    if (events.ok()) {
      for (const pb::JobEvent& e : *events) {
        if (!writer->Write(e)) return CancelledError("watcher went away");
        heartbeat->Sent(e.seq());
        *after_seq = e.seq();
        if (e.kind() == pb::STATE && IsTerminal(e.state())) return true;
      }
      if (static_cast<int>(events->size()) == kPage) continue;
      if (events->empty()) {
        StatusOr<JobRecord> r = store->Get(id);
        if (r.status().code() == StatusCode::kNotFound) return r.status();
        if (r.ok() && IsTerminal(r->job.state()) &&
            NowUnixMs() - r->job.finished_unix_ms() > kEndGraceMs) {
          *latest = std::move(r).value();
          return false;
        }
      }
    }
    if (!heartbeat->BeatIfQuiet(writer)) {
      return CancelledError("watcher went away");
    }
    // The database may be restarting: keep the watcher and try again.
    generation = store->WaitForChange(generation, kPoll);
  }
}

}  // namespace mg::server
