#include "server/store/sqlite_job_store.h"

#include <spdlog/spdlog.h>
#include <sqlite3.h>

#include <cstring>

#include "server/store/quota_refusals.h"
#include "server/util/clock.h"

namespace mg::server {

namespace {

// Queryable columns are copies of fields of the serialized record; the blobs
// are authoritative for everything else.
constexpr char kSchema[] = R"sql(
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
  raw_photos BLOB NOT NULL
);
CREATE INDEX IF NOT EXISTS jobs_tenant ON jobs (tenant, seq);
CREATE INDEX IF NOT EXISTS jobs_state ON jobs (state, seq);
CREATE INDEX IF NOT EXISTS jobs_cache ON jobs (tenant, cache_key, state);
DROP INDEX IF EXISTS jobs_idem;
)sql";

// Each idempotency key names one job of its tenant, decided by the index
// at commit. Older databases may hold duplicates: the later jobs keep
// everything but the key.
constexpr char kUniqueKeys[] = R"sql(
UPDATE jobs SET idempotency_key = '' WHERE idempotency_key != '' AND seq NOT IN
  (SELECT MIN(seq) FROM jobs WHERE idempotency_key != ''
   GROUP BY tenant, idempotency_key);
CREATE UNIQUE INDEX IF NOT EXISTS jobs_idem_key ON jobs (tenant, idempotency_key)
  WHERE idempotency_key != '';
)sql";

constexpr char kColumns[] =
    "seq, tenant, idempotency_key, cache_key, stored_bytes, job, raw_photos, "
    "request_hash";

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
  // The current row of a SELECT of kColumns.
  Status ReadRecord(JobRecord* r) {
    r->seq = Int(0);
    r->tenant = Blob(1);
    r->idempotency_key = Blob(2);
    r->cache_key = Blob(3);
    r->stored_bytes = Int(4);
    r->request_hash = Blob(7);
    if (!r->job.ParseFromString(Blob(5)) ||
        !r->raw_photos.ParseFromString(Blob(6))) {
      return DataLossError("job store: unreadable record at seq " +
                           std::to_string(r->seq));
    }
    return OkStatus();
  }

 private:
  std::string Blob(int col) {
    const void* data = sqlite3_column_blob(stmt_, col);
    int n = sqlite3_column_bytes(stmt_, col);
    return data ? std::string(static_cast<const char*>(data), n) : "";
  }

  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  int rc_;
};

StatusOr<std::unique_ptr<SqliteJobStore>> SqliteJobStore::Open(
    const std::string& path) {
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
  std::unique_ptr<SqliteJobStore> store(new SqliteJobStore(db));
  MG_RETURN_IF_ERROR(store->Exec("PRAGMA journal_mode=WAL;"));
  MG_RETURN_IF_ERROR(store->Exec("PRAGMA synchronous=FULL;"));
  MG_RETURN_IF_ERROR(store->Exec(kSchema));
  MG_ASSIGN_OR_RETURN(
      int64_t has_hash,
      store->QueryInt("SELECT COUNT(*) FROM pragma_table_info('jobs') WHERE "
                      "name = 'request_hash'",
                      {}));
  if (has_hash == 0) {
    MG_RETURN_IF_ERROR(store->Exec(
        "ALTER TABLE jobs ADD COLUMN request_hash TEXT NOT NULL DEFAULT '';"));
  }
  // label and updated_ms (ListJobs filters) came after the first schema.
  for (const char* column : {"label TEXT NOT NULL DEFAULT ''",
                             "updated_ms INTEGER NOT NULL DEFAULT 0"}) {
    const std::string name(column, std::strchr(column, ' '));
    MG_ASSIGN_OR_RETURN(
        int64_t present,
        store->QueryInt(
            "SELECT COUNT(*) FROM pragma_table_info('jobs') WHERE name = ?1",
            {name}));
    if (present == 0) {
      MG_RETURN_IF_ERROR(
          store->Exec(std::string("ALTER TABLE jobs ADD COLUMN ") + column));
    }
  }
  MG_RETURN_IF_ERROR(store->Exec(kUniqueKeys));
  if (int cleared = sqlite3_changes(db); cleared > 0) {
    spdlog::warn(
        "job store: {} job(s) shared an idempotency key with an earlier job; "
        "their key was cleared (the jobs are kept)",
        cleared);
  }
  return store;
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
  std::lock_guard<std::mutex> lock(mu_);
  return InsertLocked(record);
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
  std::lock_guard<std::mutex> lock(mu_);
  // IMMEDIATE: the write lock is taken before the counts are read, so no
  // other connection to the file can insert in between.
  MG_RETURN_IF_ERROR(Exec("BEGIN IMMEDIATE;"));
  StatusOr<std::optional<JobRecord>> result = AdmitLocked(record, limits);
  if (result.ok() && !result->has_value()) {
    if (Status s = Exec("COMMIT;"); !s.ok()) {
      Exec("ROLLBACK;");
      return s;
    }
  } else {
    Exec("ROLLBACK;");
  }
  return result;
}

StatusOr<std::optional<JobRecord>> SqliteJobStore::AdmitLocked(
    JobRecord* record, const StoreQuotas& limits) {
  if (!record->idempotency_key.empty()) {
    MG_ASSIGN_OR_RETURN(
        std::vector<JobRecord> holders,
        QueryLocked(std::string("SELECT ") + kColumns +
                        " FROM jobs WHERE tenant = ?1 AND idempotency_key = ?2"
                        " AND idempotency_key != '' LIMIT 1",
                    {record->tenant, record->idempotency_key}));
    if (!holders.empty()) {
      return std::optional<JobRecord>(std::move(holders.front()));
    }
  }
  const int64_t queued = static_cast<int64_t>(pb::QUEUED);
  const int64_t running = static_cast<int64_t>(pb::RUNNING);
  if (record->job.state() == pb::QUEUED && limits.queue_limit > 0) {
    MG_ASSIGN_OR_RETURN(
        int64_t n,
        QueryIntLocked("SELECT COUNT(*) FROM jobs WHERE state = ?1", {queued}));
    if (n >= limits.queue_limit) {
      return QueueFullRefusal(n, limits.queue_limit);
    }
  }
  if (record->job.state() == pb::QUEUED && limits.tenant_max_active > 0) {
    MG_ASSIGN_OR_RETURN(int64_t n,
                        QueryIntLocked("SELECT COUNT(*) FROM jobs WHERE "
                                       "tenant = ?1 AND state IN (?2, ?3)",
                                       {record->tenant, queued, running}));
    if (n >= limits.tenant_max_active) {
      return TenantQuotaRefusal(n, limits.tenant_max_active);
    }
  }
  if (limits.tenant_max_bytes > 0) {
    MG_ASSIGN_OR_RETURN(
        int64_t stored,
        QueryIntLocked("SELECT COALESCE(SUM(stored_bytes), 0) FROM jobs WHERE "
                       "tenant = ?1",
                       {record->tenant}));
    if (stored + record->stored_bytes > limits.tenant_max_bytes) {
      return TenantStorageRefusal(stored, record->stored_bytes,
                                  limits.tenant_max_bytes);
    }
  }
  MG_RETURN_IF_ERROR(InsertLocked(record));
  return std::optional<JobRecord>();
}

Status SqliteJobStore::Update(const JobRecord& record) {
  std::lock_guard<std::mutex> lock(mu_);
  pb::Job job = record.job;
  job.set_updated_unix_ms(NowUnixMs());
  Statement st(db_,
               "UPDATE jobs SET state = ?2, finished_ms = ?3, cache_key = ?4, "
               "stored_bytes = ?5, job = ?6, updated_ms = ?7 WHERE id = ?1");
  MG_RETURN_IF_ERROR(st.status());
  st.BindText(1, job.id());
  st.Bind(2, static_cast<int64_t>(job.state()));
  st.Bind(3, job.finished_unix_ms());
  st.BindText(4, record.cache_key);
  st.Bind(5, record.stored_bytes);
  st.BindBlob(6, job.SerializeAsString());
  st.Bind(7, job.updated_unix_ms());
  MG_RETURN_IF_ERROR(st.StepDone());
  if (sqlite3_changes(db_) == 0) {
    return NotFoundError("job " + record.job.id() + " not found");
  }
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
  if (rows.empty()) return std::optional<JobRecord>();
  return std::optional<JobRecord>(std::move(rows.front()));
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
  MG_ASSIGN_OR_RETURN(
      std::optional<JobRecord> row,
      QueryFirst(std::string("SELECT ") + kColumns + " FROM jobs WHERE id = ?1",
                 {id}));
  if (!row) return NotFoundError("job " + id + " not found");
  return std::move(*row);
}

StatusOr<std::vector<JobRecord>> SqliteJobStore::List(const JobQuery& q) {
  std::string sql = std::string("SELECT ") + kColumns + " FROM jobs WHERE 1";
  std::vector<Arg> args;
  auto next = [&args] { return "?" + std::to_string(args.size()); };
  if (!q.tenant.empty()) {
    args.emplace_back(q.tenant);
    sql += " AND tenant = " + next();
  }
  if (!q.states.empty()) {
    sql += " AND state IN (";
    for (size_t i = 0; i < q.states.size(); ++i) {
      args.emplace_back(static_cast<int64_t>(q.states[i]));
      sql += (i ? ", " : "") + next();
    }
    sql += ")";
  }
  if (q.before_seq > 0) {
    args.emplace_back(q.before_seq);
    sql += " AND seq < " + next();
  }
  if (q.finished_before_ms > 0) {
    args.emplace_back(q.finished_before_ms);
    sql += " AND finished_ms > 0 AND finished_ms < " + next();
  }
  if (!q.label.empty()) {
    args.emplace_back(q.label);
    sql += " AND label = " + next();
  }
  if (q.updated_after_ms > 0) {
    args.emplace_back(q.updated_after_ms);
    sql += " AND updated_ms > " + next();
  }
  sql += q.oldest_first ? " ORDER BY seq ASC" : " ORDER BY seq DESC";
  if (q.limit > 0) sql += " LIMIT " + std::to_string(q.limit);
  return Query(sql, args);
}

Status SqliteJobStore::Delete(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "DELETE FROM jobs WHERE id = ?1", {id});
  MG_RETURN_IF_ERROR(st.status());
  return st.StepDone();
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

StatusOr<int64_t> SqliteJobStore::StoredBytes(const std::string& tenant) {
  return QueryInt(
      "SELECT COALESCE(SUM(stored_bytes), 0) FROM jobs WHERE tenant = ?1",
      {tenant});
}

StatusOr<std::optional<JobRecord>> SqliteJobStore::FindByIdempotencyKey(
    const std::string& tenant, const std::string& key) {
  return QueryFirst(std::string("SELECT ") + kColumns +
                        " FROM jobs WHERE tenant = ?1 AND idempotency_key = ?2 "
                        "AND idempotency_key != '' LIMIT 1",
                    {tenant, key});
}

StatusOr<std::optional<JobRecord>> SqliteJobStore::FindSucceeded(
    const std::string& tenant, const std::string& cache_key) {
  return QueryFirst(std::string("SELECT ") + kColumns +
                        " FROM jobs WHERE tenant = ?1 AND cache_key = ?2 AND "
                        "state = ?3 ORDER BY seq DESC LIMIT 1",
                    {tenant, cache_key, static_cast<int64_t>(pb::SUCCEEDED)});
}

}  // namespace mg::server
