#include "server/jobs/orphan_sweep.h"

#include <spdlog/spdlog.h>

#include <filesystem>

#include "server/jobs/attempt_files.h"
#include "server/util/files.h"

namespace mg::server {

namespace fs = std::filesystem;

SweepCounts SweepOrphans(JobStore* store, const std::string& data_dir,
                         std::chrono::seconds min_age) {
  SweepCounts counts;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(data_dir + "/jobs", ec)) {
    const std::string id = entry.path().filename().string();
    StatusOr<JobRecord> r = store->Get(id);
    if (r.ok()) {
      counts.attempt_folders += RemoveSupersededAttempts(data_dir, *r);
      continue;
    }
    if (r.status().code() != StatusCode::kNotFound) continue;
    std::error_code age_ec;
    const auto age = fs::file_time_type::clock::now() -
                     fs::last_write_time(entry.path(), age_ec);
    if (age_ec || age < min_age) continue;
    spdlog::warn("removing {}: no job refers to it", entry.path().string());
    RemoveTree(entry.path().string());
    ++counts.job_folders;
  }
  return counts;
}

}  // namespace mg::server
