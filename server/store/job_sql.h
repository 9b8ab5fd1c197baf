// The SQL both job stores share: the record's columns, reading a row of
// them, and the List query. SqliteJobStore and PgJobStore differ only in
// dialect (placeholders, column types, locking).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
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
// The SELECT of JobStore::List; `placeholder(n)` spells parameter n
// ("?1" in SQLite, "$1" in PostgreSQL).
SqlStatement ListStatement(const JobQuery& q,
                           const std::function<std::string(int)>& placeholder);

}  // namespace mg::server
