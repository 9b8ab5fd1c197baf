// WatchJob on a shared store: a job's events come from the store's event
// log (server/events/event_log.h), whichever replica runs the job; a
// LISTEN/NOTIFY wake-up brings new ones, polling is the fallback.
#pragma once

#include <grpcpp/grpcpp.h>
#include <grpcpp/support/sync_stream.h>

#include <string>

#include "server/api/watch_heartbeat.h"
#include "server/store/job_store.h"

namespace mg::server {

// Writes the events of `id` after *after_seq (advanced as it writes), and
// heartbeats while there are none, until its terminal STATE event: true. False
// when the job is finished but the log lacks its end (the replica died between
// the commit and the flush); *latest is then its record, for the caller to
// answer from.
StatusOr<bool> StreamStoreEvents(JobStore* store, grpc::ServerContext* ctx,
                                 const std::string& id, int64_t* after_seq,
                                 grpc::ServerWriter<pb::JobEvent>* writer,
                                 WatchHeartbeat* heartbeat, JobRecord* latest);

}  // namespace mg::server
