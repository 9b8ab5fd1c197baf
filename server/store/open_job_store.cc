#include "server/store/open_job_store.h"

#include <spdlog/spdlog.h>

#include "server/store/pg_job_store.h"
#include "server/store/sqlite_job_store.h"

namespace mg::server {

StatusOr<std::unique_ptr<JobStore>> OpenJobStore(const ServerConfig& config) {
  const auto lease_ms = static_cast<int64_t>(config.lease_seconds * 1000);
  if (!config.shared_store()) {
    MG_ASSIGN_OR_RETURN(std::unique_ptr<SqliteJobStore> sqlite,
                        SqliteJobStore::Open(config.data_dir + "/jobs.db"));
    MG_RETURN_IF_ERROR(sqlite->RegisterReplica(lease_ms));
    return std::unique_ptr<JobStore>(std::move(sqlite));
  }
  MG_ASSIGN_OR_RETURN(
      std::unique_ptr<PgJobStore> pg,
      PgJobStore::Open(config.store, config.replica, config.store_connections));
  MG_RETURN_IF_ERROR(pg->RegisterReplica(lease_ms));
  spdlog::info("job store {} shared; this replica is {}",
               RedactedUrl(config.store), config.replica);
  return std::unique_ptr<JobStore>(std::move(pg));
}

}  // namespace mg::server
