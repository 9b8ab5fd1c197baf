// JobStore on an SQLite file in WAL mode with synchronous=FULL: a committed
// transition survives kill -9 and power loss. The jobs table is the queue,
// as on PostgreSQL (pg_job_store.h); the schema moves by numbered
// migrations, and a file written before they existed is migrated in place.
#pragma once

#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <variant>
#include <vector>

#include "server/store/job_sql.h"
#include "server/store/job_store.h"

struct sqlite3;

namespace mg::server {

class SqliteJobStore : public JobStore {
 public:
  // `replica` names this instance's claims. One server uses the file at a
  // time (DATA's lock, server/app/data_dir_lock.h); instances in one
  // process may share it.
  static StatusOr<std::unique_ptr<SqliteJobStore>> Open(
      const std::string& path, std::string replica = "embedded");
  ~SqliteJobStore() override;

  Status Insert(JobRecord* record) override;
  StatusOr<std::optional<JobRecord>> InsertAdmitted(
      JobRecord* record, const StoreQuotas& limits) override;
  Status Update(const JobRecord& record) override;
  Status Update(const JobRecord& record,
                const BeforeCommit& before_commit) override;
  StatusOr<JobRecord> Get(const std::string& id) override;
  Status Ping() override;
  StatusOr<std::vector<JobRecord>> List(const JobQuery& query) override;
  Status Delete(const std::string& id) override;
  StatusOr<std::map<pb::JobState, int64_t>> CountByState(
      const std::string& tenant) override;
  StatusOr<int64_t> StoredBytes(const std::string& tenant) override;
  StatusOr<std::optional<JobRecord>> FindByIdempotencyKey(
      const std::string& tenant, const std::string& key) override;
  StatusOr<std::optional<JobRecord>> FindSucceeded(
      const std::string& tenant, const std::string& cache_key) override;

  const std::string& replica() const override { return replica_; }
  // The file's lock already excludes a second server: registering takes
  // the name and ends the leases of a previous process at once.
  Status RegisterReplica(int64_t lease_ms) override;
  Status RetireReplica() override { return OkStatus(); }
  StatusOr<std::optional<JobRecord>> Claim(int64_t lease_ms) override;
  StatusOr<std::vector<LeaseCheck>> Renew(const std::vector<LeaseRef>& leases,
                                          int64_t lease_ms) override;
  StatusOr<std::vector<JobRecord>> RequeueExpired(
      const CrashVerdict& quarantine) override;
  Status RequestCancel(const std::string& id) override;
  Status AppendEvents(
      const std::vector<std::pair<std::string, pb::JobEvent>>& events) override;
  StatusOr<std::vector<pb::JobEvent>> Events(const std::string& id,
                                             int64_t after_seq,
                                             int limit) override;
  // Wakes on this instance's writes at once and on other connections'
  // commits (PRAGMA data_version) within kOtherWritersPoll.
  int64_t WaitForChange(int64_t seen,
                        std::chrono::milliseconds timeout) override;
  StatusOr<bool> HoldMetricsLeadership() override { return true; }

 private:
  // A prepared statement, defined in the .cc; nested so that it may bind Args.
  class Statement;
  using Arg = SqlArg;
  static constexpr auto kOtherWritersPoll = std::chrono::milliseconds(100);

  SqliteJobStore(sqlite3* db, std::string replica)
      : replica_(std::move(replica)), db_(db) {}
  Status Exec(const std::string& sql);
  Status Migrate();
  Status MigrateUnversioned();  // a file from before schema_version
  // Runs `body` in BEGIN IMMEDIATE ... COMMIT (mu_ held by the caller);
  // rolls back when it fails. IMMEDIATE takes the write lock first, so what the
  // body reads stays true until it commits.
  Status InTransaction(const std::function<Status()>& body);
  // The *Locked calls expect mu_ held.
  Status InsertLocked(JobRecord* record);
  StatusOr<std::optional<JobRecord>> AdmitLocked(JobRecord* record,
                                                 const StoreQuotas& limits);
  StatusOr<std::vector<JobRecord>> QueryLocked(const std::string& sql,
                                               const std::vector<Arg>& args);
  StatusOr<int64_t> QueryIntLocked(const std::string& sql,
                                   const std::vector<Arg>& args);
  // Writes the record's columns where `condition` holds (after `id = ?1`;
  // `extra` binds from ?10 on); returns the rows changed.
  StatusOr<int64_t> WriteRowLocked(const JobRecord& r,
                                   const std::string& condition,
                                   const std::vector<Arg>& extra);
  // Runs a SELECT of the record columns; `args` bind to ?1, ?2, ...
  StatusOr<std::vector<JobRecord>> Query(const std::string& sql,
                                         const std::vector<Arg>& args);
  // Query's first row, if any.
  StatusOr<std::optional<JobRecord>> QueryFirst(const std::string& sql,
                                                const std::vector<Arg>& args);
  StatusOr<int64_t> QueryInt(const std::string& sql,
                             const std::vector<Arg>& args);
  void Announce();            // bumps the generation: waiters re-read
  void NoticeOtherWriters();  // Announce when another connection committed

  const std::string replica_;
  std::mutex mu_;  // guards db_, held_ and data_version_
  sqlite3* db_;
  // The (job, attempt) pairs this instance claimed and still leases.
  std::set<std::pair<std::string, int>> held_;
  int64_t data_version_ = -1;

  std::mutex change_mu_;
  std::condition_variable change_cv_;
  int64_t generation_ = 0;
};

}  // namespace mg::server
