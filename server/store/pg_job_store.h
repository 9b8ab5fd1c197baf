// JobStore on PostgreSQL for many mgserver replicas: the queue, leases,
// quotas, idempotency keys and the event log live in the database; the
// server creates and migrates the schema (schema_version table).
#pragma once

#include <atomic>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "server/store/job_store.h"
#include "server/store/pg_connection.h"
#include "server/store/pg_pool.h"

namespace mg::server {

class PgJobStore : public JobStore {
 public:
  // Connects to `url` (a pool of `connections` for the store's calls, one
  // for the metrics leadership, one listening), migrates the schema and
  // starts listening for changes other replicas announce.
  static constexpr int kDefaultConnections = 4;
  static StatusOr<std::unique_ptr<PgJobStore>> Open(
      const std::string& url, std::string replica,
      int connections = kDefaultConnections);
  ~PgJobStore() override;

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
  Status RegisterReplica(int64_t lease_ms) override;
  Status RetireReplica() override;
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
  int64_t WaitForChange(int64_t seen,
                        std::chrono::milliseconds timeout) override;
  // A session advisory lock: PostgreSQL frees it when the connection ends.
  StatusOr<bool> HoldMetricsLeadership() override;

 private:
  PgJobStore(std::unique_ptr<PgPool> pool, std::unique_ptr<PgConnection> leader,
             std::unique_ptr<PgConnection> listener, std::string replica);
  Status Migrate();
  Status InsertRow(PgConnection* db, JobRecord* record);
  StatusOr<std::vector<JobRecord>> Query(const std::string& sql,
                                         const std::vector<PgParam>& params);
  StatusOr<std::optional<JobRecord>> QueryFirst(
      const std::string& sql, const std::vector<PgParam>& params);
  // Writes the record's columns where `condition` holds (after `id = $1`).
  StatusOr<int64_t> WriteRow(PgConnection* db, const JobRecord& r,
                             const std::string& condition,
                             std::vector<PgParam> extra);
  // held_, under held_mu_: whether this replica holds an attempt of `id`,
  // or `lease`; and forgetting `lease`.
  bool Holds(const std::string& id);
  bool Holds(const LeaseRef& lease);
  void Release(const LeaseRef& lease);
  void ListenLoop();
  void Announce();  // bumps the generation: watchers re-read

  const std::string replica_;
  std::unique_ptr<PgPool> pool_;
  // The metrics leadership is a session lock: it needs one connection.
  std::mutex leader_mu_;
  std::unique_ptr<PgConnection> leader_;
  std::mutex held_mu_;
  // The (job, attempt) pairs this replica claimed and still leases.
  std::set<std::pair<std::string, int>> held_;

  std::unique_ptr<PgConnection> listener_;
  std::thread listen_thread_;
  std::atomic<bool> stop_{false};
  std::mutex change_mu_;
  std::condition_variable change_cv_;
  int64_t generation_ = 0;
};

}  // namespace mg::server
