#include "server/store/sqlite_job_store.h"

#include <spdlog/spdlog.h>
#include <sqlite3.h>

#include <algorithm>
#include <cstring>
#include <iterator>

#include "server/store/job_sql.h"
#include "server/store/quotas.h"
#include "server/util/clock.h"

namespace mg::server {

namespace {

// Queryable columns are copies of fields of the serialized record; the blobs
// are authoritative for everything else. Version 1 is the schema of files
// from before numbered migrations (MigrateUnversioned brings those to it).
constexpr char kFirstSchema[] = R"sql(
CREATE TABLE IF NOT EXISTS jobs (
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  id TEXT NOT NULL UNIQUE,
  tenant TEXT NOT NULL,
  state INTEGER NOT NULL,
  finished_ms INTEGER NOT NULL DEFAULT 0,
  idempotency_key TEXT NOT NULL DEFAULT '',
  cache_key TEXT NOT NULL DEFAULT '',
  stored_bytes INTEGER NOT NULL DEFAULT 0,
  job BLOB NOT NULL,
  raw_photos BLOB NOT NULL,
  request_hash TEXT NOT NULL DEFAULT '',
  label TEXT NOT NULL DEFAULT '',
  updated_ms INTEGER NOT NULL DEFAULT 0
);
CREATE INDEX IF NOT EXISTS jobs_tenant ON jobs (tenant, seq);
CREATE INDEX IF NOT EXISTS jobs_state ON jobs (state, seq);
CREATE INDEX IF NOT EXISTS jobs_cache ON jobs (tenant, cache_key, state);
DROP INDEX IF EXISTS jobs_idem;
CREATE UNIQUE INDEX IF NOT EXISTS jobs_idem_key ON jobs (tenant, idempotency_key)
  WHERE idempotency_key != '';
)sql";

// Each entry migrates the schema from version i + 1 to i + 2, in one
// transaction; a server never runs on a schema newer than it knows.
const char* const kMigrations[] = {
    // 2: the jobs table becomes the queue (leases, cancels, the event log).
    R"sql(
ALTER TABLE jobs ADD COLUMN replica TEXT NOT NULL DEFAULT '';
ALTER TABLE jobs ADD COLUMN attempts INTEGER NOT NULL DEFAULT 0;
ALTER TABLE jobs ADD COLUMN lease_expires_ms INTEGER NOT NULL DEFAULT 0;
ALTER TABLE jobs ADD COLUMN cancel_requested INTEGER NOT NULL DEFAULT 0;
ALTER TABLE jobs ADD COLUMN event_seq INTEGER NOT NULL DEFAULT 0;
ALTER TABLE jobs ADD COLUMN version INTEGER NOT NULL DEFAULT 1;
CREATE INDEX jobs_lease ON jobs (lease_expires_ms) WHERE state = 2;
CREATE TABLE events (
  job_id TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  seq INTEGER NOT NULL,
  event BLOB NOT NULL,
  PRIMARY KEY (job_id, seq)
);
)sql",
    // 3: fair shares: when each tenant's job was last claimed.
    R"sql(
CREATE TABLE tenant_shares (
  tenant TEXT PRIMARY KEY,
  last_served INTEGER NOT NULL
);
)sql",
};
constexpr int64_t kSchemaVersion =
    1 + static_cast<int64_t>(std::size(kMigrations));

// Files from before a schema version held duplicate idempotency keys: the
// later jobs keep everything but the key.
constexpr char kClearDuplicateKeys[] = R"sql(
UPDATE jobs SET idempotency_key = '' WHERE idempotency_key != '' AND seq NOT IN
  (SELECT MIN(seq) FROM jobs WHERE idempotency_key != ''
   GROUP BY tenant, idempotency_key);
)sql";

std::string Placeholder(int n) { return "?" + std::to_string(n); }

int64_t StateArg(pb::JobState s) { return static_cast<int64_t>(s); }

}  // namespace

class SqliteJobStore::Statement {
 public:
  // Prepares `sql` and binds `args` to ?1, ?2, ...: integers as integers,
  // strings as text.
  Statement(sqlite3* db, const std::string& sql,
            const std::vector<Arg>& args = {})
      : db_(db) {
    rc_ = sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt_, nullptr);
    if (rc_ != SQLITE_OK) return;
    for (size_t i = 0; i < args.size(); ++i) {
      if (const auto* v = std::get_if<int64_t>(&args[i])) {
        Bind(static_cast<int>(i + 1), *v);
      } else {
        BindText(static_cast<int>(i + 1), std::get<std::string>(args[i]));
      }
    }
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Status status() const {
    if (rc_ == SQLITE_OK) return OkStatus();
    return InternalError(std::string("job store: ") + sqlite3_errmsg(db_));
  }
  void Bind(int index, int64_t v) { sqlite3_bind_int64(stmt_, index, v); }
  void BindBlob(int index, const std::string& v) {
    sqlite3_bind_blob(stmt_, index, v.data(), static_cast<int>(v.size()),
                      SQLITE_TRANSIENT);
  }
  void BindText(int index, const std::string& v) {
    sqlite3_bind_text(stmt_, index, v.data(), static_cast<int>(v.size()),
                      SQLITE_TRANSIENT);
  }
  // SQLITE_ROW, SQLITE_DONE or an error code.
  int Step() { return sqlite3_step(stmt_); }
  Status StepDone() {
    int rc = Step();
    if (rc == SQLITE_DONE) return OkStatus();
    if (rc == SQLITE_CONSTRAINT) {
      return Status(StatusCode::kAlreadyExists,
                    std::string("job store: ") + sqlite3_errmsg(db_));
    }
    return InternalError(std::string("job store: ") + sqlite3_errmsg(db_));
  }
  int64_t Int(int col) { return sqlite3_column_int64(stmt_, col); }
  std::string Blob(int col) {
    const void* data = sqlite3_column_blob(stmt_, col);
    int n = sqlite3_column_bytes(stmt_, col);
    return data ? std::string(static_cast<const char*>(data), n) : "";
  }
  // The current row of a SELECT of kRecordColumns.
  Status ReadRecord(JobRecord* r) {
    RecordRow row{[this](int col) { return Int(col); },
                  [this](int col) { return Blob(col); },
                  [this](int col) { return Blob(col); }};
    return server::ReadRecord(row, r);
  }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  int rc_;
};

StatusOr<std::unique_ptr<SqliteJobStore>> SqliteJobStore::Open(
    const std::string& path, std::string replica) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(
          path.c_str(), &db,
          SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
          nullptr) != SQLITE_OK) {
    std::string msg = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    return InternalError("cannot open job store " + path + ": " + msg);
  }
  sqlite3_busy_timeout(db, 5000);
  std::unique_ptr<SqliteJobStore> store(
      new SqliteJobStore(db, std::move(replica)));
  MG_RETURN_IF_ERROR(store->Exec("PRAGMA journal_mode=WAL;"));
  MG_RETURN_IF_ERROR(store->Exec("PRAGMA synchronous=FULL;"));
  // Deleting a job deletes its events.
  MG_RETURN_IF_ERROR(store->Exec("PRAGMA foreign_keys=ON;"));
  if (Status s = store->Migrate(); !s.ok()) {
    return Status(s.code(), "job store " + path + ": " + s.message());
  }
  return store;
}

Status SqliteJobStore::Migrate() {
  return InTransaction([this]() -> Status {
    MG_RETURN_IF_ERROR(
        Exec("CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT "
             "NULL);"));
    MG_ASSIGN_OR_RETURN(
        int64_t version,
        QueryIntLocked("SELECT COALESCE(MAX(version), 0) FROM schema_version",
                       {}));
    if (version > kSchemaVersion) {
      return FailedPreconditionError(
          "schema is version " + std::to_string(version) +
          ", newer than this mgserver knows (" +
          std::to_string(kSchemaVersion) + "); upgrade mgserver");
    }
    if (version == 0) {
      MG_RETURN_IF_ERROR(MigrateUnversioned());
      version = 1;
    }
    for (; version < kSchemaVersion; ++version) {
      MG_RETURN_IF_ERROR(Exec(kMigrations[version - 1]));
      spdlog::info("job store: schema migrated to version {}", version + 1);
    }
    MG_RETURN_IF_ERROR(Exec("DELETE FROM schema_version;"));
    return Exec("INSERT INTO schema_version VALUES (" +
                std::to_string(kSchemaVersion) + ");");
  });
}

Status SqliteJobStore::MigrateUnversioned() {
  MG_ASSIGN_OR_RETURN(int64_t existing,
                      QueryIntLocked("SELECT COUNT(*) FROM sqlite_master WHERE "
                                     "type = 'table' AND name = 'jobs'",
                                     {}));
  if (existing > 0) {
    // request_hash, label and updated_ms came after the first jobs table.
    for (const char* column : {"request_hash TEXT NOT NULL DEFAULT ''",
                               "label TEXT NOT NULL DEFAULT ''",
                               "updated_ms INTEGER NOT NULL DEFAULT 0"}) {
      const std::string name(column, std::strchr(column, ' '));
      MG_ASSIGN_OR_RETURN(int64_t present,
                          QueryIntLocked("SELECT COUNT(*) FROM "
                                         "pragma_table_info('jobs') WHERE "
                                         "name = ?1",
                                         {name}));
      if (present == 0) {
        MG_RETURN_IF_ERROR(
            Exec(std::string("ALTER TABLE jobs ADD COLUMN ") + column));
      }
    }
    MG_RETURN_IF_ERROR(Exec(kClearDuplicateKeys));
    if (int cleared = sqlite3_changes(db_); cleared > 0) {
      spdlog::warn(
          "job store: {} job(s) shared an idempotency key with an earlier "
          "job; their key was cleared (the jobs are kept)",
          cleared);
    }
  }
  return Exec(kFirstSchema);
}

Status SqliteJobStore::InTransaction(const std::function<Status()>& body) {
  MG_RETURN_IF_ERROR(Exec("BEGIN IMMEDIATE;"));
  Status s = body();
  if (s.ok()) s = Exec("COMMIT;");
  if (!s.ok()) {
    (void)Exec("ROLLBACK;");
    return s;
  }
  return OkStatus();
}

SqliteJobStore::~SqliteJobStore() { sqlite3_close(db_); }

Status SqliteJobStore::Exec(const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    return InternalError("job store: " + msg);
  }
  return OkStatus();
}

Status SqliteJobStore::Insert(JobRecord* record) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    MG_RETURN_IF_ERROR(InsertLocked(record));
  }
  Announce();
  return OkStatus();
}

Status SqliteJobStore::InsertLocked(JobRecord* record) {
  record->job.set_updated_unix_ms(NowUnixMs());
  Statement st(db_,
               "INSERT INTO jobs (id, tenant, state, finished_ms, "
               "idempotency_key, cache_key, stored_bytes, job, raw_photos, "
               "request_hash, label, updated_ms) VALUES (?1, ?2, ?3, ?4, ?5, "
               "?6, ?7, ?8, ?9, ?10, ?11, ?12)");
  MG_RETURN_IF_ERROR(st.status());
  st.BindText(1, record->job.id());
  st.BindText(2, record->tenant);
  st.Bind(3, static_cast<int64_t>(record->job.state()));
  st.Bind(4, record->job.finished_unix_ms());
  st.BindText(5, record->idempotency_key);
  st.BindText(6, record->cache_key);
  st.Bind(7, record->stored_bytes);
  st.BindBlob(8, record->job.SerializeAsString());
  st.BindBlob(9, record->raw_photos.SerializeAsString());
  st.BindText(10, record->request_hash);
  st.BindText(11, record->job.label());
  st.Bind(12, record->job.updated_unix_ms());
  MG_RETURN_IF_ERROR(st.StepDone());
  record->seq = sqlite3_last_insert_rowid(db_);
  return OkStatus();
}

StatusOr<std::optional<JobRecord>> SqliteJobStore::InsertAdmitted(
    JobRecord* record, const StoreQuotas& limits) {
  std::optional<JobRecord> holder;
  {
    std::lock_guard<std::mutex> lock(mu_);
    MG_RETURN_IF_ERROR(InTransaction([&]() -> Status {
      MG_ASSIGN_OR_RETURN(holder, AdmitLocked(record, limits));
      // The key's holder: nothing was written.
      return OkStatus();
    }));
  }
  if (!holder) Announce();
  return holder;
}

StatusOr<std::optional<JobRecord>> SqliteJobStore::AdmitLocked(
    JobRecord* record, const StoreQuotas& limits) {
  if (!record->idempotency_key.empty()) {
    MG_ASSIGN_OR_RETURN(
        std::vector<JobRecord> holders,
        QueryLocked(std::string("SELECT ") + kRecordColumns +
                        " FROM jobs WHERE tenant = ?1 AND idempotency_key = ?2"
                        " AND idempotency_key != '' LIMIT 1",
                    {record->tenant, record->idempotency_key}));
    if (!holders.empty()) {
      return std::optional<JobRecord>(std::move(holders.front()));
    }
  }
  QuotaUsage usage;
  MG_ASSIGN_OR_RETURN(
      usage.queued, QueryIntLocked("SELECT COUNT(*) FROM jobs WHERE state = ?1",
                                   {StateArg(pb::QUEUED)}));
  MG_ASSIGN_OR_RETURN(usage.tenant_active,
                      QueryIntLocked("SELECT COUNT(*) FROM jobs WHERE "
                                     "tenant = ?1 AND state IN (?2, ?3)",
                                     {record->tenant, StateArg(pb::QUEUED),
                                      StateArg(pb::RUNNING)}));
  MG_ASSIGN_OR_RETURN(
      usage.tenant_bytes,
      QueryIntLocked("SELECT COALESCE(SUM(stored_bytes), 0) FROM jobs WHERE "
                     "tenant = ?1",
                     {record->tenant}));
  MG_RETURN_IF_ERROR(CheckQuotas(
      limits, usage, record->job.state() == pb::QUEUED, record->stored_bytes));
  MG_RETURN_IF_ERROR(InsertLocked(record));
  return std::optional<JobRecord>();
}

StatusOr<int64_t> SqliteJobStore::WriteRowLocked(
    const JobRecord& r, const std::string& condition,
    const std::vector<Arg>& extra) {
  const bool running = r.job.state() == pb::RUNNING;
  pb::Job job = r.job;
  job.set_updated_unix_ms(NowUnixMs());
  Statement st(db_,
               std::string("UPDATE jobs SET state = ?2, finished_ms = ?3, "
                           "cache_key = ?4, stored_bytes = ?5, replica = ?6, "
                           "attempts = ?7, job = ?8, updated_ms = ?9, "
                           "version = version + 1") +
                   (running ? "" : ", lease_expires_ms = 0") +
                   " WHERE id = ?1 AND " + condition);
  MG_RETURN_IF_ERROR(st.status());
  st.BindText(1, job.id());
  st.Bind(2, StateArg(job.state()));
  st.Bind(3, job.finished_unix_ms());
  st.BindText(4, r.cache_key);
  st.Bind(5, r.stored_bytes);
  st.BindText(6, running ? job.replica() : "");
  st.Bind(7, job.attempts());
  st.BindBlob(8, job.SerializeAsString());
  st.Bind(9, job.updated_unix_ms());
  for (size_t i = 0; i < extra.size(); ++i) {
    const int index = static_cast<int>(10 + i);
    if (const auto* v = std::get_if<int64_t>(&extra[i])) {
      st.Bind(index, *v);
    } else {
      st.BindText(index, std::get<std::string>(extra[i]));
    }
  }
  MG_RETURN_IF_ERROR(st.StepDone());
  return sqlite3_changes(db_);
}

Status SqliteJobStore::Update(const JobRecord& r) { return Update(r, {}); }

Status SqliteJobStore::Update(const JobRecord& r,
                              const BeforeCommit& before_commit) {
  const std::string& id = r.job.id();
  {
    std::lock_guard<std::mutex> lock(mu_);
    const bool run = HoldsAnyAttempt(held_, id);
    // BEGIN IMMEDIATE holds the file's write lock until the commit: no
    // other instance claims the job while before_commit runs.
    Status written = InTransaction([&]() -> Status {
      SqlStatement fence = UpdateCondition(r, run, replica_, 10, Placeholder);
      MG_ASSIGN_OR_RETURN(int64_t changed,
                          WriteRowLocked(r, fence.sql, fence.args));
      if (changed == 0) {
        Statement now(db_, "SELECT replica, attempts FROM jobs WHERE id = ?1",
                      {id});
        MG_RETURN_IF_ERROR(now.status());
        const bool exists = now.Step() == SQLITE_ROW;
        return UpdateRefused(r, exists, run, exists ? now.Blob(0) : "",
                             exists ? now.Int(1) : 0);
      }
      return before_commit ? before_commit() : OkStatus();
    });
    if (!written.ok() || r.job.state() != pb::RUNNING) {
      held_.erase({id, r.job.attempts()});
    }
    MG_RETURN_IF_ERROR(written);
  }
  Announce();
  return OkStatus();
}

StatusOr<std::vector<JobRecord>> SqliteJobStore::Query(
    const std::string& sql, const std::vector<Arg>& args) {
  std::lock_guard<std::mutex> lock(mu_);
  return QueryLocked(sql, args);
}

StatusOr<std::vector<JobRecord>> SqliteJobStore::QueryLocked(
    const std::string& sql, const std::vector<Arg>& args) {
  Statement st(db_, sql, args);
  MG_RETURN_IF_ERROR(st.status());
  std::vector<JobRecord> out;
  int rc;
  while ((rc = st.Step()) == SQLITE_ROW) {
    JobRecord r;
    MG_RETURN_IF_ERROR(st.ReadRecord(&r));
    out.push_back(std::move(r));
  }
  if (rc != SQLITE_DONE) {
    return InternalError(std::string("job store: ") + sqlite3_errmsg(db_));
  }
  return out;
}

StatusOr<std::optional<JobRecord>> SqliteJobStore::QueryFirst(
    const std::string& sql, const std::vector<Arg>& args) {
  MG_ASSIGN_OR_RETURN(std::vector<JobRecord> rows, Query(sql, args));
  return FirstOf(std::move(rows));
}

StatusOr<int64_t> SqliteJobStore::QueryInt(const std::string& sql,
                                           const std::vector<Arg>& args) {
  std::lock_guard<std::mutex> lock(mu_);
  return QueryIntLocked(sql, args);
}

StatusOr<int64_t> SqliteJobStore::QueryIntLocked(const std::string& sql,
                                                 const std::vector<Arg>& args) {
  Statement st(db_, sql, args);
  MG_RETURN_IF_ERROR(st.status());
  if (st.Step() != SQLITE_ROW) {
    return InternalError(std::string("job store: ") + sqlite3_errmsg(db_));
  }
  return st.Int(0);
}

StatusOr<JobRecord> SqliteJobStore::Get(const std::string& id) {
  MG_ASSIGN_OR_RETURN(std::optional<JobRecord> row,
                      QueryFirst(std::string("SELECT ") + kRecordColumns +
                                     " FROM jobs WHERE id = ?1",
                                 {id}));
  if (!row) return NotFoundError("job " + id + " not found");
  return std::move(*row);
}

StatusOr<std::vector<JobRecord>> SqliteJobStore::List(const JobQuery& q) {
  SqlStatement st = ListStatement(q, Placeholder);
  return Query(st.sql, st.args);
}

Status SqliteJobStore::Delete(const std::string& id) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    ForgetJob(&held_, id);
    Statement st(db_, "DELETE FROM jobs WHERE id = ?1", {id});
    MG_RETURN_IF_ERROR(st.status());
    MG_RETURN_IF_ERROR(st.StepDone());
  }
  Announce();
  return OkStatus();
}

StatusOr<std::map<pb::JobState, int64_t>> SqliteJobStore::CountByState(
    const std::string& tenant) {
  std::map<pb::JobState, int64_t> out;
  for (int s = pb::QUEUED; s <= pb::CANCELLED; ++s) {
    std::vector<Arg> args = {static_cast<int64_t>(s)};
    std::string sql = "SELECT COUNT(*) FROM jobs WHERE state = ?1";
    if (!tenant.empty()) {
      sql += " AND tenant = ?2";
      args.emplace_back(tenant);
    }
    MG_ASSIGN_OR_RETURN(out[static_cast<pb::JobState>(s)], QueryInt(sql, args));
  }
  return out;
}

Status SqliteJobStore::Ping() { return QueryInt("SELECT 1", {}).status(); }

StatusOr<int64_t> SqliteJobStore::StoredBytes(const std::string& tenant) {
  return QueryInt(
      "SELECT COALESCE(SUM(stored_bytes), 0) FROM jobs WHERE tenant = ?1",
      {tenant});
}

StatusOr<std::optional<JobRecord>> SqliteJobStore::FindByIdempotencyKey(
    const std::string& tenant, const std::string& key) {
  return QueryFirst(std::string("SELECT ") + kRecordColumns +
                        " FROM jobs WHERE tenant = ?1 AND idempotency_key = ?2 "
                        "AND idempotency_key != '' LIMIT 1",
                    {tenant, key});
}

StatusOr<std::optional<JobRecord>> SqliteJobStore::FindSucceeded(
    const std::string& tenant, const std::string& cache_key) {
  return QueryFirst(std::string("SELECT ") + kRecordColumns +
                        " FROM jobs WHERE tenant = ?1 AND cache_key = ?2 AND "
                        "state = ?3 ORDER BY seq DESC LIMIT 1",
                    {tenant, cache_key, static_cast<int64_t>(pb::SUCCEEDED)});
}

Status SqliteJobStore::RegisterReplica(int64_t /*lease_ms*/) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    Statement st(db_,
                 "UPDATE jobs SET lease_expires_ms = 0 WHERE state = ?1 AND "
                 "replica = ?2",
                 {StateArg(pb::RUNNING), replica_});
    MG_RETURN_IF_ERROR(st.status());
    MG_RETURN_IF_ERROR(st.StepDone());
  }
  Announce();
  return OkStatus();
}

StatusOr<std::optional<JobRecord>> SqliteJobStore::Claim(int64_t lease_ms) {
  std::optional<JobRecord> claimed;
  {
    std::lock_guard<std::mutex> lock(mu_);
    MG_RETURN_IF_ERROR(InTransaction([&]() -> Status {
      const int64_t now = NowUnixMs();
      MG_ASSIGN_OR_RETURN(
          std::vector<JobRecord> rows,
          QueryLocked(std::string("UPDATE jobs SET state = ?1, replica = ?2, "
                                  "lease_expires_ms = ?3, updated_ms = ?4, "
                                  "version = version + 1 WHERE seq = (") +
                          FairShareNextSql(Placeholder, 5, 1) + ") RETURNING " +
                          kRecordColumns,
                      {StateArg(pb::RUNNING), replica_, now + lease_ms, now,
                       StateArg(pb::QUEUED)}));
      if (rows.empty()) return OkStatus();
      JobRecord& r = rows.front();
      // The blob follows the columns the claim set.
      MarkClaimed(&r, replica_, now);
      Statement st(db_,
                   "UPDATE jobs SET attempts = ?2, job = ?3 WHERE id = ?1");
      MG_RETURN_IF_ERROR(st.status());
      st.BindText(1, r.job.id());
      st.Bind(2, r.job.attempts());
      st.BindBlob(3, r.job.SerializeAsString());
      MG_RETURN_IF_ERROR(st.StepDone());
      Statement served(db_, MarkServedSql(Placeholder, 1), {r.tenant});
      MG_RETURN_IF_ERROR(served.status());
      MG_RETURN_IF_ERROR(served.StepDone());
      claimed = std::move(r);
      return OkStatus();
    }));
    if (claimed) held_.insert({claimed->job.id(), claimed->job.attempts()});
  }
  if (claimed) Announce();
  return claimed;
}

StatusOr<std::vector<LeaseCheck>> SqliteJobStore::Renew(
    const std::vector<LeaseRef>& leases, int64_t lease_ms) {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<LeaseCheck> out;
  MG_RETURN_IF_ERROR(InTransaction([&]() -> Status {
    out.clear();
    for (const LeaseRef& lease : leases) {
      LeaseCheck check;
      check.id = lease.id;
      check.attempt = lease.attempt;
      if (held_.count({lease.id, lease.attempt}) > 0) {
        Statement st(db_,
                     "UPDATE jobs SET lease_expires_ms = ?2 WHERE id = ?1 AND "
                     "state = ?3 AND replica = ?4 AND attempts = ?5 RETURNING "
                     "cancel_requested",
                     {lease.id, NowUnixMs() + lease_ms, StateArg(pb::RUNNING),
                      replica_, static_cast<int64_t>(lease.attempt)});
        MG_RETURN_IF_ERROR(st.status());
        const int rc = st.Step();
        check.held = rc == SQLITE_ROW;
        check.cancel_requested = check.held && st.Int(0) != 0;
        if (rc != SQLITE_ROW && rc != SQLITE_DONE) {
          return InternalError("job store: renewing " + lease.id + ": " +
                               sqlite3_errmsg(db_));
        }
      }
      out.push_back(check);
    }
    return OkStatus();
  }));
  for (const LeaseCheck& c : out) {
    if (!c.held) held_.erase({c.id, c.attempt});
  }
  return out;
}

StatusOr<std::vector<JobRecord>> SqliteJobStore::RequeueExpired(
    const CrashVerdict& quarantine) {
  std::vector<JobRecord> changed;
  {
    std::lock_guard<std::mutex> lock(mu_);
    MG_RETURN_IF_ERROR(InTransaction([&]() -> Status {
      MG_ASSIGN_OR_RETURN(
          changed,
          QueryLocked(std::string("SELECT ") + kRecordColumns +
                          " FROM jobs WHERE state = ?1 AND lease_expires_ms < "
                          "?2 ORDER BY seq",
                      {StateArg(pb::RUNNING), NowUnixMs()}));
      for (JobRecord& r : changed) {
        Requeue(&r, quarantine);
        MG_RETURN_IF_ERROR(WriteRowLocked(r, "1", {}).status());
        r.version += 1;
        held_.erase({r.job.id(), r.job.attempts()});
      }
      return OkStatus();
    }));
  }
  if (!changed.empty()) Announce();
  return changed;
}

Status SqliteJobStore::RequestCancel(const std::string& id) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    Statement st(db_, "UPDATE jobs SET cancel_requested = 1 WHERE id = ?1",
                 {id});
    MG_RETURN_IF_ERROR(st.status());
    MG_RETURN_IF_ERROR(st.StepDone());
  }
  Announce();
  return OkStatus();
}

Status SqliteJobStore::AppendEvents(
    const std::vector<std::pair<std::string, pb::JobEvent>>& events) {
  if (events.empty()) return OkStatus();
  std::map<std::string, std::vector<pb::JobEvent>> by_job = EventsByJob(events);
  {
    std::lock_guard<std::mutex> lock(mu_);
    MG_RETURN_IF_ERROR(InTransaction([&]() -> Status {
      for (auto& [id, list] : by_job) {
        // The job row's counter numbers its events, whoever writes them.
        const auto n = static_cast<int64_t>(list.size());
        Statement bump(db_,
                       "UPDATE jobs SET event_seq = event_seq + ?2 WHERE id = "
                       "?1 RETURNING event_seq",
                       {id, n});
        MG_RETURN_IF_ERROR(bump.status());
        if (bump.Step() != SQLITE_ROW) continue;  // deleted meanwhile
        int64_t seq = bump.Int(0) - n;
        for (pb::JobEvent& e : list) {
          e.set_seq(++seq);
          Statement insert(db_,
                           "INSERT INTO events (job_id, seq, event) VALUES "
                           "(?1, ?2, ?3)");
          MG_RETURN_IF_ERROR(insert.status());
          insert.BindText(1, id);
          insert.Bind(2, seq);
          insert.BindBlob(3, e.SerializeAsString());
          MG_RETURN_IF_ERROR(insert.StepDone());
        }
      }
      return OkStatus();
    }));
  }
  Announce();
  return OkStatus();
}

StatusOr<std::vector<pb::JobEvent>> SqliteJobStore::Events(
    const std::string& id, int64_t after_seq, int limit) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_,
               "SELECT seq, event FROM events WHERE job_id = ?1 AND seq > ?2 "
               "ORDER BY seq LIMIT ?3",
               {id, after_seq, static_cast<int64_t>(limit)});
  MG_RETURN_IF_ERROR(st.status());
  std::vector<pb::JobEvent> out;
  int rc;
  while ((rc = st.Step()) == SQLITE_ROW) {
    MG_RETURN_IF_ERROR(
        ReadEvent(id, st.Int(0), st.Blob(1), &out.emplace_back()));
  }
  if (rc != SQLITE_DONE) {
    return InternalError("job store: reading events of " + id + ": " +
                         sqlite3_errmsg(db_));
  }
  return out;
}

void SqliteJobStore::Announce() {
  {
    std::lock_guard<std::mutex> lock(change_mu_);
    ++generation_;
  }
  change_cv_.notify_all();
}

void SqliteJobStore::NoticeOtherWriters() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    StatusOr<int64_t> read = QueryIntLocked("PRAGMA data_version", {});
    if (!read.ok() || *read == data_version_) return;
    const bool first = data_version_ < 0;
    data_version_ = *read;
    if (first) return;
  }
  Announce();
}

int64_t SqliteJobStore::WaitForChange(int64_t seen,
                                      std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    NoticeOtherWriters();
    std::unique_lock<std::mutex> lock(change_mu_);
    const auto now = std::chrono::steady_clock::now();
    if (generation_ != seen || now >= deadline) return generation_;
    change_cv_.wait_for(lock,
                        std::min<std::chrono::steady_clock::duration>(
                            deadline - now, kOtherWritersPoll),
                        [&] { return generation_ != seen; });
  }
}

}  // namespace mg::server
