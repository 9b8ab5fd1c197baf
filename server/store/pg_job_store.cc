#include "server/store/pg_job_store.h"

#include <poll.h>
#include <spdlog/spdlog.h>

#include "server/store/job_sql.h"
#include "server/store/pg_pool.h"
#include "server/store/quotas.h"
#include "server/util/clock.h"

namespace mg::server {

namespace {

// Each entry migrates the schema from version i to i + 1, in one
// transaction; a server never runs on a schema newer than it knows.
// Queryable columns copy fields of the serialized record; the blobs are
// authoritative for everything else.
const char* const kMigrations[] = {
    R"sql(
CREATE TABLE jobs (
  seq BIGSERIAL PRIMARY KEY,
  id TEXT NOT NULL UNIQUE,
  tenant TEXT NOT NULL,
  state INTEGER NOT NULL,
  finished_ms BIGINT NOT NULL DEFAULT 0,
  idempotency_key TEXT NOT NULL DEFAULT '',
  request_hash TEXT NOT NULL DEFAULT '',
  label TEXT NOT NULL DEFAULT '',
  updated_ms BIGINT NOT NULL DEFAULT 0,
  cache_key TEXT NOT NULL DEFAULT '',
  stored_bytes BIGINT NOT NULL DEFAULT 0,
  replica TEXT NOT NULL DEFAULT '',
  attempts INTEGER NOT NULL DEFAULT 0,
  lease_expires_ms BIGINT NOT NULL DEFAULT 0,
  cancel_requested BOOLEAN NOT NULL DEFAULT FALSE,
  event_seq BIGINT NOT NULL DEFAULT 0,
  version BIGINT NOT NULL DEFAULT 1,
  job BYTEA NOT NULL,
  raw_photos BYTEA NOT NULL
);
CREATE INDEX jobs_tenant ON jobs (tenant, seq);
CREATE INDEX jobs_state ON jobs (state, seq);
CREATE INDEX jobs_cache ON jobs (tenant, cache_key, state);
CREATE UNIQUE INDEX jobs_idem ON jobs (tenant, idempotency_key)
  WHERE idempotency_key <> '';
CREATE INDEX jobs_updated ON jobs (tenant, updated_ms);
CREATE INDEX jobs_lease ON jobs (lease_expires_ms) WHERE state = 2;
CREATE TABLE events (
  job_id TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  seq BIGINT NOT NULL,
  event BYTEA NOT NULL,
  PRIMARY KEY (job_id, seq)
);
CREATE TABLE replicas (
  name TEXT PRIMARY KEY,
  expires_ms BIGINT NOT NULL
);
)sql",
    // 2: fair shares: when each tenant's job was last claimed.
    R"sql(
CREATE TABLE tenant_shares (
  tenant TEXT PRIMARY KEY,
  last_served BIGINT NOT NULL
);
)sql",
    // 3: what admission reads, per tenant, instead of counting the jobs
    // table: kept by a trigger in the transaction of every change of a
    // job's state or bytes, so no write can forget it. Counts QUEUED (1) and
    // QUEUED or RUNNING (2) jobs.
    R"sql(
CREATE TABLE tenant_counts (
  tenant TEXT PRIMARY KEY,
  queued BIGINT NOT NULL,
  active BIGINT NOT NULL,
  stored_bytes BIGINT NOT NULL
);
INSERT INTO tenant_counts
  SELECT tenant, COUNT(*) FILTER (WHERE state = 1),
         COUNT(*) FILTER (WHERE state IN (1, 2)), SUM(stored_bytes)
  FROM jobs GROUP BY tenant;
CREATE FUNCTION jobs_count() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
  IF TG_OP <> 'INSERT' THEN
    UPDATE tenant_counts SET queued = queued - (OLD.state = 1)::int,
        active = active - (OLD.state IN (1, 2))::int,
        stored_bytes = stored_bytes - OLD.stored_bytes
      WHERE tenant = OLD.tenant;
  END IF;
  IF TG_OP <> 'DELETE' THEN
    INSERT INTO tenant_counts VALUES (NEW.tenant, (NEW.state = 1)::int,
        (NEW.state IN (1, 2))::int, NEW.stored_bytes)
      ON CONFLICT (tenant) DO UPDATE SET
        queued = tenant_counts.queued + EXCLUDED.queued,
        active = tenant_counts.active + EXCLUDED.active,
        stored_bytes = tenant_counts.stored_bytes + EXCLUDED.stored_bytes;
  END IF;
  RETURN NULL;
END $$;
CREATE TRIGGER jobs_count_rows AFTER INSERT OR DELETE ON jobs
  FOR EACH ROW EXECUTE FUNCTION jobs_count();
CREATE TRIGGER jobs_count_changes AFTER UPDATE ON jobs FOR EACH ROW
  WHEN (OLD.state <> NEW.state OR OLD.stored_bytes <> NEW.stored_bytes OR
        OLD.tenant <> NEW.tenant)
  EXECUTE FUNCTION jobs_count();
)sql",
};

// Milliseconds since the epoch on the database's clock: every lease is
// judged by one clock, whatever the replicas' clocks say.
constexpr char kNowMs[] =
    "(extract(epoch from clock_timestamp()) * 1000)::bigint";
constexpr char kChannel[] = "mg_changes";
// Advisory lock key serialising migrations of replicas starting at once.
constexpr int64_t kMigrationLock = 0x6d67736572766500;  // "mgserve"
constexpr int64_t kAdmissionLock = kMigrationLock + 1;
constexpr int64_t kMetricsLeaderLock = kMigrationLock + 2;
// Claims choose among tenants: one at a time cluster-wide, so that two
// replicas never both see a tenant with no running job.
constexpr int64_t kClaimLock = kMigrationLock + 3;
std::string Placeholder(int n) { return "$" + std::to_string(n); }
constexpr auto kListenPoll = std::chrono::milliseconds(250);

// Row `i` of a SELECT of kRecordColumns.
Status ReadRecord(const PgRows& rows, int i, JobRecord* r) {
  RecordRow row{[&](int col) { return rows.Int(i, col); },
                [&](int col) { return rows.Text(i, col); },
                [&](int col) { return rows.Bytes(i, col); }};
  return server::ReadRecord(row, r);
}

PgParam State(pb::JobState s) { return PgInt(static_cast<int64_t>(s)); }

std::vector<PgParam> PgParams(const std::vector<SqlArg>& args) {
  std::vector<PgParam> params;
  for (const SqlArg& arg : args) {
    if (const auto* v = std::get_if<int64_t>(&arg)) {
      params.push_back(PgInt(*v));
    } else {
      params.push_back({std::get<std::string>(arg)});
    }
  }
  return params;
}

// Rolls back unless committed: every early return of a transaction.
class Transaction {
 public:
  explicit Transaction(PgConnection* db) : conn_(db) {}
  ~Transaction() {
    if (open_) conn_->Rollback();
  }
  Status Begin() {
    MG_RETURN_IF_ERROR(conn_->Begin());
    open_ = true;
    return OkStatus();
  }
  Status Commit() {
    open_ = false;
    return conn_->Commit();
  }

 private:
  PgConnection* conn_;
  bool open_ = false;
};

}  // namespace

PgJobStore::PgJobStore(std::unique_ptr<PgPool> pool,
                       std::unique_ptr<PgConnection> leader,
                       std::unique_ptr<PgConnection> listener,
                       std::string replica)
    : replica_(std::move(replica)),
      pool_(std::move(pool)),
      leader_(std::move(leader)),
      listener_(std::move(listener)) {}

StatusOr<std::unique_ptr<PgJobStore>> PgJobStore::Open(const std::string& url,
                                                       std::string replica,
                                                       int connections) {
  MG_ASSIGN_OR_RETURN(std::unique_ptr<PgPool> pool,
                      PgPool::Open(url, connections));
  MG_ASSIGN_OR_RETURN(std::unique_ptr<PgConnection> leader,
                      PgConnection::Open(url));
  MG_ASSIGN_OR_RETURN(std::unique_ptr<PgConnection> listener,
                      PgConnection::Open(url));
  std::unique_ptr<PgJobStore> store(
      new PgJobStore(std::move(pool), std::move(leader), std::move(listener),
                     std::move(replica)));
  MG_RETURN_IF_ERROR(store->Migrate());
  MG_RETURN_IF_ERROR(
      store->listener_->Exec(std::string("LISTEN ") + kChannel).status());
  store->listen_thread_ = std::thread([s = store.get()] { s->ListenLoop(); });
  return store;
}

PgJobStore::~PgJobStore() {
  stop_ = true;
  if (listen_thread_.joinable()) listen_thread_.join();
}

Status PgJobStore::Migrate() {
  PgPool::Lease db = pool_->Acquire();
  Transaction tx(db.get());
  MG_RETURN_IF_ERROR(tx.Begin());
  MG_RETURN_IF_ERROR(
      db->Exec("SELECT pg_advisory_xact_lock($1)", {PgInt(kMigrationLock)})
          .status());
  MG_RETURN_IF_ERROR(db->Exec("CREATE TABLE IF NOT EXISTS schema_version "
                              "(version INTEGER NOT NULL)")
                         .status());
  MG_ASSIGN_OR_RETURN(PgRows v, db->Exec("SELECT COALESCE(MAX(version), 0) "
                                         "FROM schema_version"));
  const int64_t known = std::size(kMigrations);
  int64_t version = v.Int(0, 0);
  if (version > known) {
    return FailedPreconditionError(
        "job store schema is version " + std::to_string(version) +
        ", newer than this mgserver knows (" + std::to_string(known) +
        "); upgrade mgserver");
  }
  for (; version < known; ++version) {
    MG_RETURN_IF_ERROR(db->Exec(kMigrations[version]).status());
    spdlog::info("job store: schema migrated to version {}", version + 1);
  }
  MG_RETURN_IF_ERROR(db->Exec("DELETE FROM schema_version").status());
  MG_RETURN_IF_ERROR(
      db->Exec("INSERT INTO schema_version VALUES ($1)", {PgInt(known)})
          .status());
  return tx.Commit();
}

bool PgJobStore::Holds(const std::string& id) {
  std::lock_guard<std::mutex> lock(held_mu_);
  return HoldsAnyAttempt(held_, id);
}

bool PgJobStore::Holds(const LeaseRef& lease) {
  std::lock_guard<std::mutex> lock(held_mu_);
  return held_.count({lease.id, lease.attempt}) > 0;
}

void PgJobStore::Release(const LeaseRef& lease) {
  std::lock_guard<std::mutex> lock(held_mu_);
  held_.erase({lease.id, lease.attempt});
}

StatusOr<std::vector<JobRecord>> PgJobStore::Query(
    const std::string& sql, const std::vector<PgParam>& params) {
  PgPool::Lease db = pool_->Acquire();
  MG_ASSIGN_OR_RETURN(PgRows rows, db->Exec(sql, params));
  std::vector<JobRecord> out(rows.size());
  for (int i = 0; i < rows.size(); ++i) {
    MG_RETURN_IF_ERROR(ReadRecord(rows, i, &out[i]));
  }
  return out;
}

StatusOr<std::optional<JobRecord>> PgJobStore::QueryFirst(
    const std::string& sql, const std::vector<PgParam>& params) {
  MG_ASSIGN_OR_RETURN(std::vector<JobRecord> rows, Query(sql, params));
  return FirstOf(std::move(rows));
}

Status PgJobStore::InsertRow(PgConnection* db, JobRecord* r) {
  r->job.set_updated_unix_ms(NowUnixMs());
  MG_ASSIGN_OR_RETURN(
      PgRows rows,
      db->Exec("INSERT INTO jobs (id, tenant, state, finished_ms, "
               "idempotency_key, request_hash, cache_key, stored_bytes, job, "
               "raw_photos, label, updated_ms) VALUES ($1, $2, $3, $4, $5, "
               "$6, $7, $8, $9, $10, $11, $12) RETURNING seq, version",
               {{r->job.id()},
                {r->tenant},
                State(r->job.state()),
                PgInt(r->job.finished_unix_ms()),
                {r->idempotency_key},
                {r->request_hash},
                {r->cache_key},
                PgInt(r->stored_bytes),
                PgParam::Bytes(r->job.SerializeAsString()),
                PgParam::Bytes(r->raw_photos.SerializeAsString()),
                {r->job.label()},
                PgInt(r->job.updated_unix_ms())}));
  r->seq = rows.Int(0, 0);
  r->version = rows.Int(0, 1);
  return db->Exec("SELECT pg_notify($1, '')", {{kChannel}}).status();
}

Status PgJobStore::Insert(JobRecord* r) {
  PgPool::Lease db = pool_->Acquire();
  return InsertRow(db.get(), r);
}

StatusOr<std::optional<JobRecord>> PgJobStore::InsertAdmitted(
    JobRecord* r, const StoreQuotas& limits) {
  PgPool::Lease db = pool_->Acquire();
  const std::string sql_holder = std::string("SELECT ") + kRecordColumns +
                                 " FROM jobs WHERE tenant = $1 AND "
                                 "idempotency_key = $2 AND $2 <> ''";
  auto holder = [&]() -> StatusOr<std::optional<JobRecord>> {
    MG_ASSIGN_OR_RETURN(
        PgRows rows, db->Exec(sql_holder, {{r->tenant}, {r->idempotency_key}}));
    if (rows.size() == 0) return std::optional<JobRecord>();
    JobRecord found;
    MG_RETURN_IF_ERROR(ReadRecord(rows, 0, &found));
    return std::optional<JobRecord>(std::move(found));
  };
  Transaction tx(db.get());
  MG_RETURN_IF_ERROR(tx.Begin());
  // One admission at a time cluster-wide: the counts below stay true until
  // the insert commits (only admissions add queued or active jobs). Each
  // reads the tenants' counter rows, never the jobs table.
  MG_RETURN_IF_ERROR(
      db->Exec("SELECT pg_advisory_xact_lock($1)", {PgInt(kAdmissionLock)})
          .status());
  MG_ASSIGN_OR_RETURN(std::optional<JobRecord> existing, holder());
  if (existing) return existing;
  MG_ASSIGN_OR_RETURN(
      PgRows counts,
      db->Exec("SELECT COALESCE(SUM(queued), 0), COALESCE(SUM(active) FILTER "
               "(WHERE tenant = $1), 0), COALESCE(SUM(stored_bytes) FILTER "
               "(WHERE tenant = $1), 0) FROM tenant_counts",
               {{r->tenant}}));
  QuotaUsage usage;
  usage.queued = counts.Int(0, 0);
  usage.tenant_active = counts.Int(0, 1);
  usage.tenant_bytes = counts.Int(0, 2);
  MG_RETURN_IF_ERROR(CheckQuotas(limits, usage, r->job.state() == pb::QUEUED,
                                 r->stored_bytes));
  MG_RETURN_IF_ERROR(InsertRow(db.get(), r));
  MG_RETURN_IF_ERROR(tx.Commit());
  return std::optional<JobRecord>();
}

StatusOr<int64_t> PgJobStore::WriteRow(PgConnection* db, const JobRecord& r,
                                       const std::string& condition,
                                       std::vector<PgParam> extra) {
  const bool running = r.job.state() == pb::RUNNING;
  pb::Job job = r.job;
  job.set_updated_unix_ms(NowUnixMs());
  std::vector<PgParam> params = {{job.id()},
                                 State(job.state()),
                                 PgInt(job.finished_unix_ms()),
                                 {r.cache_key},
                                 PgInt(r.stored_bytes),
                                 {running ? job.replica() : ""},
                                 PgInt(job.attempts()),
                                 PgParam::Bytes(job.SerializeAsString()),
                                 PgInt(job.updated_unix_ms())};
  params.insert(params.end(), extra.begin(), extra.end());
  MG_ASSIGN_OR_RETURN(
      PgRows rows,
      db->Exec(std::string("UPDATE jobs SET state = $2, finished_ms = $3, "
                           "cache_key = $4, stored_bytes = $5, replica = $6, "
                           "attempts = $7, job = $8, updated_ms = $9, "
                           "version = version + 1") +
                   (running ? "" : ", lease_expires_ms = 0") +
                   " WHERE id = $1 AND " + condition,
               params));
  return rows.affected();
}

Status PgJobStore::Update(const JobRecord& r) { return Update(r, {}); }

Status PgJobStore::Update(const JobRecord& r,
                          const BeforeCommit& before_commit) {
  PgPool::Lease db = pool_->Acquire();
  const std::string& id = r.job.id();
  const bool run = Holds(id);
  // The checked row stays locked until the commit: no claim or requeue
  // takes the job while before_commit runs. The write comes after it, so
  // that the tenant's counter row (migration 3) is locked only briefly.
  auto write = [&]() -> Status {
    Transaction tx(db.get());
    MG_RETURN_IF_ERROR(tx.Begin());
    SqlStatement check = UpdateCondition(r, run, replica_, 2, Placeholder);
    std::vector<PgParam> params = PgParams(check.args);
    params.insert(params.begin(), {id});
    MG_ASSIGN_OR_RETURN(PgRows fenced,
                        db->Exec("SELECT 1 FROM jobs WHERE id = $1 AND " +
                                     check.sql + " FOR UPDATE",
                                 params));
    if (fenced.size() == 0) {
      MG_ASSIGN_OR_RETURN(
          PgRows now,
          db->Exec("SELECT replica, attempts FROM jobs WHERE id = $1", {{id}}));
      const bool exists = now.size() == 1;
      return UpdateRefused(r, exists, run, exists ? now.Text(0, 0) : "",
                           exists ? now.Int(0, 1) : 0);
    }
    if (before_commit) MG_RETURN_IF_ERROR(before_commit());
    SqlStatement fence = UpdateCondition(r, run, replica_, 10, Placeholder);
    MG_RETURN_IF_ERROR(
        WriteRow(db.get(), r, fence.sql, PgParams(fence.args)).status());
    MG_RETURN_IF_ERROR(
        db->Exec("SELECT pg_notify($1, '')", {{kChannel}}).status());
    return tx.Commit();
  };
  Status written = write();
  if (!written.ok() || r.job.state() != pb::RUNNING) {
    Release({id, r.job.attempts()});
  }
  return written;
}

StatusOr<JobRecord> PgJobStore::Get(const std::string& id) {
  MG_ASSIGN_OR_RETURN(std::optional<JobRecord> row,
                      QueryFirst(std::string("SELECT ") + kRecordColumns +
                                     " FROM jobs WHERE id = $1",
                                 {{id}}));
  if (!row) return NotFoundError("job " + id + " not found");
  return std::move(*row);
}

StatusOr<std::vector<JobRecord>> PgJobStore::List(const JobQuery& q) {
  SqlStatement st = ListStatement(q, Placeholder);
  return Query(st.sql, PgParams(st.args));
}

Status PgJobStore::Delete(const std::string& id) {
  PgPool::Lease db = pool_->Acquire();
  {
    std::lock_guard<std::mutex> held_lock(held_mu_);
    ForgetJob(&held_, id);
  }
  MG_RETURN_IF_ERROR(
      db->Exec("DELETE FROM jobs WHERE id = $1", {{id}}).status());
  // A replica running the job renews at once, finds its lease gone and
  // stops the run (server/jobs/lease_keeper.h).
  return db->Exec("SELECT pg_notify($1, $2)", {{kChannel}, {id}}).status();
}

StatusOr<std::map<pb::JobState, int64_t>> PgJobStore::CountByState(
    const std::string& tenant) {
  PgPool::Lease db = pool_->Acquire();
  MG_ASSIGN_OR_RETURN(
      PgRows rows,
      db->Exec("SELECT state, COUNT(*) FROM jobs WHERE ($1 = '' OR tenant = "
               "$1) GROUP BY state",
               {{tenant}}));
  std::map<pb::JobState, int64_t> out;
  for (int s = pb::QUEUED; s <= pb::CANCELLED; ++s) {
    out[static_cast<pb::JobState>(s)] = 0;
  }
  for (int i = 0; i < rows.size(); ++i) {
    out[static_cast<pb::JobState>(rows.Int(i, 0))] = rows.Int(i, 1);
  }
  return out;
}

Status PgJobStore::Ping() {
  PgPool::Lease db = pool_->Acquire();
  return db->Exec("SELECT 1").status();
}

StatusOr<int64_t> PgJobStore::StoredBytes(const std::string& tenant) {
  PgPool::Lease db = pool_->Acquire();
  MG_ASSIGN_OR_RETURN(PgRows rows,
                      db->Exec("SELECT COALESCE(SUM(stored_bytes), 0) FROM "
                               "tenant_counts WHERE tenant = $1",
                               {{tenant}}));
  return rows.Int(0, 0);
}

StatusOr<std::optional<JobRecord>> PgJobStore::FindByIdempotencyKey(
    const std::string& tenant, const std::string& key) {
  return QueryFirst(std::string("SELECT ") + kRecordColumns +
                        " FROM jobs WHERE tenant = $1 AND idempotency_key = "
                        "$2 ORDER BY seq LIMIT 1",
                    {{tenant}, {key}});
}

StatusOr<std::optional<JobRecord>> PgJobStore::FindSucceeded(
    const std::string& tenant, const std::string& cache_key) {
  return QueryFirst(std::string("SELECT ") + kRecordColumns +
                        " FROM jobs WHERE tenant = $1 AND cache_key = $2 AND "
                        "state = $3 ORDER BY seq DESC LIMIT 1",
                    {{tenant}, {cache_key}, State(pb::SUCCEEDED)});
}

Status PgJobStore::RegisterReplica(int64_t lease_ms) {
  PgPool::Lease db = pool_->Acquire();
  MG_ASSIGN_OR_RETURN(
      PgRows rows,
      db->Exec(std::string("INSERT INTO replicas (name, expires_ms) VALUES "
                           "($1, ") +
                   kNowMs +
                   " + $2) ON CONFLICT (name) DO UPDATE SET expires_ms = "
                   "EXCLUDED.expires_ms WHERE replicas.expires_ms < " +
                   kNowMs + " RETURNING name",
               {{replica_}, PgInt(lease_ms)}));
  if (rows.size() == 1) {
    // A previous process of this name died running these.
    return db
        ->Exec(
            "UPDATE jobs SET lease_expires_ms = 0 WHERE state = $1 AND "
            "replica = $2",
            {State(pb::RUNNING), {replica_}})
        .status();
  }
  return FailedPreconditionError(
      "replica name " + replica_ +
      " is held by a live mgserver (it renewed its lease within the last " +
      std::to_string(lease_ms / 1000) +
      " s); give this one another --replica name");
}

Status PgJobStore::RetireReplica() {
  PgPool::Lease db = pool_->Acquire();
  return db->Exec("DELETE FROM replicas WHERE name = $1", {{replica_}})
      .status();
}

StatusOr<std::optional<JobRecord>> PgJobStore::Claim(int64_t lease_ms) {
  PgPool::Lease db = pool_->Acquire();
  Transaction tx(db.get());
  MG_RETURN_IF_ERROR(tx.Begin());
  MG_RETURN_IF_ERROR(
      db->Exec("SELECT pg_advisory_xact_lock($1)", {PgInt(kClaimLock)})
          .status());
  MG_ASSIGN_OR_RETURN(
      PgRows rows,
      db->Exec(std::string("SELECT ") + kRecordColumns +
                   " FROM jobs WHERE seq = (" +
                   FairShareNextSql(Placeholder, 1, 2) + ") FOR UPDATE",
               {State(pb::QUEUED), State(pb::RUNNING)}));
  if (rows.size() == 0) return std::optional<JobRecord>();
  JobRecord r;
  MG_RETURN_IF_ERROR(ReadRecord(rows, 0, &r));
  MarkClaimed(&r, replica_, NowUnixMs());
  MG_ASSIGN_OR_RETURN(
      PgRows claimed,
      // A cancel asked of an earlier attempt stays pending: this run's
      // first renewal stops it.
      db->Exec(std::string("UPDATE jobs SET state = $2, replica = $3, "
                           "attempts = $4, job = $5, version = version + 1, "
                           "updated_ms = $7, lease_expires_ms = ") +
                   kNowMs + " + $6 WHERE id = $1 RETURNING version",
               {{r.job.id()},
                State(pb::RUNNING),
                {replica_},
                PgInt(r.job.attempts()),
                PgParam::Bytes(r.job.SerializeAsString()),
                PgInt(lease_ms),
                PgInt(r.job.updated_unix_ms())}));
  r.version = claimed.Int(0, 0);
  MG_RETURN_IF_ERROR(
      db->Exec(MarkServedSql(Placeholder, 1), {{r.tenant}}).status());
  MG_RETURN_IF_ERROR(tx.Commit());
  {
    std::lock_guard<std::mutex> held_lock(held_mu_);
    held_.insert({r.job.id(), r.job.attempts()});
  }
  return std::optional<JobRecord>(std::move(r));
}

StatusOr<std::vector<LeaseCheck>> PgJobStore::Renew(
    const std::vector<LeaseRef>& leases, int64_t lease_ms) {
  PgPool::Lease db = pool_->Acquire();
  MG_RETURN_IF_ERROR(db->Exec(std::string("UPDATE replicas SET expires_ms = ") +
                                  kNowMs + " + $2 WHERE name = $1",
                              {{replica_}, PgInt(lease_ms)})
                         .status());
  std::vector<LeaseCheck> out;
  for (const LeaseRef& lease : leases) {
    LeaseCheck check;
    check.id = lease.id;
    check.attempt = lease.attempt;
    if (Holds(lease)) {
      MG_ASSIGN_OR_RETURN(
          PgRows rows,
          db->Exec(std::string("UPDATE jobs SET lease_expires_ms = ") + kNowMs +
                       " + $2 WHERE id = $1 AND state = $3 AND replica = $4 "
                       "AND attempts = $5 RETURNING cancel_requested",
                   {{lease.id},
                    PgInt(lease_ms),
                    State(pb::RUNNING),
                    {replica_},
                    PgInt(lease.attempt)}));
      check.held = rows.size() == 1;
      check.cancel_requested = check.held && rows.Bool(0, 0);
      if (!check.held) Release({lease.id, lease.attempt});
    }
    out.push_back(check);
  }
  return out;
}

StatusOr<std::vector<JobRecord>> PgJobStore::RequeueExpired(
    const CrashVerdict& quarantine) {
  PgPool::Lease db = pool_->Acquire();
  Transaction tx(db.get());
  MG_RETURN_IF_ERROR(tx.Begin());
  MG_ASSIGN_OR_RETURN(
      PgRows rows,
      db->Exec(std::string("SELECT ") + kRecordColumns +
                   " FROM jobs WHERE state = $1 AND lease_expires_ms < " +
                   kNowMs + " ORDER BY seq FOR UPDATE SKIP LOCKED",
               {State(pb::RUNNING)}));
  std::vector<JobRecord> changed(rows.size());
  for (int i = 0; i < rows.size(); ++i) {
    JobRecord& r = changed[i];
    MG_RETURN_IF_ERROR(ReadRecord(rows, i, &r));
    Requeue(&r, quarantine);
    MG_RETURN_IF_ERROR(WriteRow(db.get(), r, "TRUE", {}).status());
    r.version += 1;
    Release({r.job.id(), r.job.attempts()});
  }
  if (!changed.empty()) {
    MG_RETURN_IF_ERROR(
        db->Exec("SELECT pg_notify($1, '')", {{kChannel}}).status());
  }
  MG_RETURN_IF_ERROR(tx.Commit());
  return changed;
}

StatusOr<bool> PgJobStore::HoldMetricsLeadership() {
  std::lock_guard<std::mutex> lock(leader_mu_);
  // Session locks stack, so this session asks only while it does not hold
  // the lock (a reconnect loses it). pg_locks shows a bigint key as its
  // high (classid) and low (objid) halves.
  MG_ASSIGN_OR_RETURN(
      PgRows rows,
      leader_->Exec(
          "SELECT CASE WHEN EXISTS (SELECT 1 FROM pg_locks WHERE "
          "locktype = 'advisory' AND granted AND pid = pg_backend_pid() "
          "AND objsubid = 1 AND (classid::bigint << 32) | "
          "objid::bigint = $1) THEN TRUE ELSE pg_try_advisory_lock($1) "
          "END",
          {PgInt(kMetricsLeaderLock)}));
  return rows.Bool(0, 0);
}

Status PgJobStore::RequestCancel(const std::string& id) {
  PgPool::Lease db = pool_->Acquire();
  MG_RETURN_IF_ERROR(
      db->Exec("UPDATE jobs SET cancel_requested = TRUE WHERE id = $1", {{id}})
          .status());
  return db->Exec("SELECT pg_notify($1, $2)", {{kChannel}, {id}}).status();
}

Status PgJobStore::AppendEvents(
    const std::vector<std::pair<std::string, pb::JobEvent>>& events) {
  if (events.empty()) return OkStatus();
  std::map<std::string, std::vector<pb::JobEvent>> by_job = EventsByJob(events);
  PgPool::Lease db = pool_->Acquire();
  Transaction tx(db.get());
  MG_RETURN_IF_ERROR(tx.Begin());
  for (auto& [id, list] : by_job) {
    // The job row's counter numbers its events: one writer at a time per
    // job, whichever replica it is.
    MG_ASSIGN_OR_RETURN(
        PgRows last,
        db->Exec("UPDATE jobs SET event_seq = event_seq + $2 WHERE id = $1 "
                 "RETURNING event_seq",
                 {{id}, PgInt(static_cast<int64_t>(list.size()))}));
    if (last.size() == 0) continue;  // deleted meanwhile
    int64_t seq = last.Int(0, 0) - static_cast<int64_t>(list.size());
    std::string sql = "INSERT INTO events (job_id, seq, event) VALUES ";
    std::vector<PgParam> params = {{id}};
    for (size_t i = 0; i < list.size(); ++i) {
      list[i].set_seq(++seq);
      params.push_back(PgInt(seq));
      params.push_back(PgParam::Bytes(list[i].SerializeAsString()));
      sql += (i ? ", ($1, $" : "($1, $") + std::to_string(params.size() - 1) +
             ", $" + std::to_string(params.size()) + ")";
    }
    MG_RETURN_IF_ERROR(db->Exec(sql, params).status());
  }
  MG_RETURN_IF_ERROR(
      db->Exec("SELECT pg_notify($1, '')", {{kChannel}}).status());
  return tx.Commit();
}

StatusOr<std::vector<pb::JobEvent>> PgJobStore::Events(const std::string& id,
                                                       int64_t after_seq,
                                                       int limit) {
  PgPool::Lease db = pool_->Acquire();
  MG_ASSIGN_OR_RETURN(
      PgRows rows,
      db->Exec("SELECT seq, event FROM events WHERE job_id = $1 AND seq > $2 "
               "ORDER BY seq LIMIT $3",
               {{id}, PgInt(after_seq), PgInt(limit)}));
  std::vector<pb::JobEvent> out(rows.size());
  for (int i = 0; i < rows.size(); ++i) {
    MG_RETURN_IF_ERROR(
        ReadEvent(id, rows.Int(i, 0), rows.Bytes(i, 1), &out[i]));
  }
  return out;
}

void PgJobStore::Announce() {
  {
    std::lock_guard<std::mutex> lock(change_mu_);
    ++generation_;
  }
  change_cv_.notify_all();
}

int64_t PgJobStore::WaitForChange(int64_t seen,
                                  std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(change_mu_);
  change_cv_.wait_for(lock, timeout, [&] { return generation_ != seen; });
  return generation_;
}

void PgJobStore::ListenLoop() {
  bool connected = true;
  while (!stop_) {
    if (!connected) {
      std::this_thread::sleep_for(kListenPoll);
      connected = listener_->Reconnect().ok() &&
                  listener_->Exec(std::string("LISTEN ") + kChannel).ok();
      if (connected) {
        spdlog::info("job store: notifications reconnected");
        Announce();  // whatever happened meanwhile: re-read
      }
      continue;
    }
    // poll, not select: a descriptor past FD_SETSIZE (a busy server's
    // 1024th) would overflow an fd_set.
    pollfd wait{listener_->socket(), POLLIN, 0};
    if (wait.fd < 0) {
      connected = false;  // the connection is gone: reconnect above
      continue;
    }
    if (poll(&wait, 1, static_cast<int>(kListenPoll.count())) <= 0) continue;
    StatusOr<int> n = listener_->ConsumeNotifications();
    if (!n.ok()) {
      spdlog::warn("{}; reconnecting", n.status().message());
      connected = false;
      continue;
    }
    if (*n > 0) Announce();
  }
}

}  // namespace mg::server
