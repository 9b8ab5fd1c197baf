// What no job needs under DATA/jobs any more: folders of no job (deleted
// while a run on some replica still wrote to it, or an upload whose record
// never committed) and attempt folders nothing resumes from
// (RemoveSupersededAttempts, attempt_files.h). Scheduler::Recover sweeps
// at start-up, the server every --orphan-sweep-seconds.
#pragma once

#include <chrono>
#include <string>

#include "server/store/job_store.h"

namespace mg::server {

// An upload renames its job folder in just before its record commits: a
// folder without a record younger than this may be one about to commit.
inline constexpr auto kUploadCommitWindow = std::chrono::minutes(10);

struct SweepCounts {
  int job_folders = 0;
  int attempt_folders = 0;
};

// Job folders without a row in `store` are removed once unchanged for
// `min_age`; a folder is judged only when the store answers for it.
SweepCounts SweepOrphans(JobStore* store, const std::string& data_dir,
                         std::chrono::seconds min_age);

}  // namespace mg::server
