// The job store --store names: the embedded SQLite file DATA/jobs.db, or a
// PostgreSQL database that replicas share (this replica registered).
#pragma once

#include <memory>

#include "server/config.h"
#include "server/store/job_store.h"

namespace mg::server {

StatusOr<std::unique_ptr<JobStore>> OpenJobStore(const ServerConfig& config);

}  // namespace mg::server
