// The SQL both job stores share: the record's columns, reading a row of
// them, and the List query. SqliteJobStore and PgJobStore differ only in
// dialect (placeholders, column types, locking).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "core/engine/status.h"
#include "server/store/job_store.h"

namespace mg::server {

// The columns of a SELECT (or RETURNING) that ReadRecord reads, in order.
inline constexpr char kRecordColumns[] =
    "seq, tenant, idempotency_key, cache_key, stored_bytes, job, raw_photos, "
    "request_hash, version";

// One row of kRecordColumns in a store's result: column `col` as an
// integer, as text, or as the bytes of a blob.
struct RecordRow {
  std::function<int64_t(int)> integer;
  std::function<std::string(int)> text;
  std::function<std::string(int)> blob;
};
// DATA_LOSS naming the seq when the serialized record does not parse.
Status ReadRecord(const RecordRow& row, JobRecord* r);

// The first of `rows`, if any (a lookup by a unique column).
std::optional<JobRecord> FirstOf(std::vector<JobRecord> rows);

// AppendEvents' batch by job, each job's events in their order: a job's
// events are numbered together, from its row's counter.
std::map<std::string, std::vector<pb::JobEvent>> EventsByJob(
    const std::vector<std::pair<std::string, pb::JobEvent>>& events);

using SqlArg = std::variant<int64_t, std::string>;
struct SqlStatement {
  std::string sql;
  std::vector<SqlArg> args;  // bound to parameters 1, 2, ...
};
// The (job, attempt) pairs a store instance claimed and still leases.
using HeldLeases = std::set<std::pair<std::string, int>>;
// Whether `held` has an attempt of job `id`: then an Update of the job is a
// run's commit, fenced by the record's own attempt, so that a stale run's
// commit fails while the same instance runs a newer attempt.
bool HoldsAnyAttempt(const HeldLeases& held, const std::string& id);
void ForgetJob(HeldLeases* held, const std::string& id);

// Update's condition after `id = <parameter 1>`, its parameters numbered
// from `first`: a run's commit (`run`) only while the job is RUNNING on
// `replica` in the record's attempt; anyone else's never over a run in
// progress, nor over a change made since the record was read (its version).
SqlStatement UpdateCondition(
    const JobRecord& r, bool run, const std::string& replica, int first,
    const std::function<std::string(int)>& placeholder);
// Why an Update of job `id` changed no row: NOT_FOUND when the row is gone,
// else ABORTED; `holder` says who holds the job now ("" when nobody).
Status UpdateRefused(const JobRecord& r, bool exists, bool run,
                     const std::string& holder, int64_t holder_attempt);

// The seq of the job a claim takes, parameters `queued` and `running`
// holding those states: the oldest queued job of the tenant with the fewest
// running jobs; between tenants with as many, the one served least recently
// (with one worker that is every claim after a job ends: 0 running against
// 0).
std::string FairShareNextSql(const std::function<std::string(int)>& placeholder,
                             int queued, int running);
// Marks the tenant in parameter `tenant` served by the latest claim.
std::string MarkServedSql(const std::function<std::string(int)>& placeholder,
                          int tenant);
// A record as its claim leaves it: RUNNING on `replica`, one attempt more,
// started at `now_ms`.
void MarkClaimed(JobRecord* r, const std::string& replica, int64_t now_ms);
// A record whose lease expired: back to QUEUED unless `quarantine` ended it
// (JobStore::RequeueExpired), on no replica.
void Requeue(JobRecord* r, const JobStore::CrashVerdict& quarantine);
// Event `seq` of job `id` from its stored bytes; DATA_LOSS naming it when
// they do not parse.
Status ReadEvent(const std::string& id, int64_t seq, const std::string& bytes,
                 pb::JobEvent* e);

// The SELECT of JobStore::List; `placeholder(n)` spells parameter n
// ("?1" in SQLite, "$1" in PostgreSQL).
SqlStatement ListStatement(const JobQuery& q,
                           const std::function<std::string(int)>& placeholder);

}  // namespace mg::server
