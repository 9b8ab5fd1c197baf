// JobStore on an SQLite file in WAL mode with synchronous=FULL: a committed
// transition survives kill -9 and power loss.
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "server/store/job_store.h"

struct sqlite3;

namespace mg::server {

class SqliteJobStore : public JobStore {
 public:
  static StatusOr<std::unique_ptr<SqliteJobStore>> Open(
      const std::string& path);
  ~SqliteJobStore() override;

  Status Insert(JobRecord* record) override;
  StatusOr<std::optional<JobRecord>> InsertAdmitted(
      JobRecord* record, const StoreQuotas& limits) override;
  Status Update(const JobRecord& record) override;
  StatusOr<JobRecord> Get(const std::string& id) override;
  StatusOr<std::vector<JobRecord>> List(const JobQuery& query) override;
  Status Delete(const std::string& id) override;
  StatusOr<std::map<pb::JobState, int64_t>> CountByState(
      const std::string& tenant) override;
  StatusOr<int64_t> StoredBytes(const std::string& tenant) override;
  StatusOr<std::optional<JobRecord>> FindByIdempotencyKey(
      const std::string& tenant, const std::string& key) override;
  StatusOr<std::optional<JobRecord>> FindSucceeded(
      const std::string& tenant, const std::string& cache_key) override;

 private:
  // A prepared statement, defined in the .cc; nested so that it may bind Args.
  class Statement;
  using Arg = std::variant<int64_t, std::string>;

  explicit SqliteJobStore(sqlite3* db) : db_(db) {}
  Status Exec(const std::string& sql);
  // The *Locked calls expect mu_ held (InsertAdmitted's transaction).
  Status InsertLocked(JobRecord* record);
  StatusOr<std::optional<JobRecord>> AdmitLocked(JobRecord* record,
                                                 const StoreQuotas& limits);
  StatusOr<std::vector<JobRecord>> QueryLocked(const std::string& sql,
                                               const std::vector<Arg>& args);
  StatusOr<int64_t> QueryIntLocked(const std::string& sql,
                                   const std::vector<Arg>& args);
  // Runs a SELECT of the record columns; `args` bind to ?1, ?2, ...
  StatusOr<std::vector<JobRecord>> Query(const std::string& sql,
                                         const std::vector<Arg>& args);
  // Query's first row, if any.
  StatusOr<std::optional<JobRecord>> QueryFirst(const std::string& sql,
                                                const std::vector<Arg>& args);
  StatusOr<int64_t> QueryInt(const std::string& sql,
                             const std::vector<Arg>& args);

  std::mutex mu_;
  sqlite3* db_;
};

}  // namespace mg::server
