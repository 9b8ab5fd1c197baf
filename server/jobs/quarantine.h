// Poison jobs: a run counts as a crash when the server died while the job
// was RUNNING and its progress mark (progress_mark.h) had not advanced
// since that run started. Start-up fails a job with max_crashes crashes in
// a row instead of running it again; a run that advanced resets the count.
// Graceful hand-backs (SIGTERM) leave the job QUEUED and never count.
#pragma once

#include <string>

#include "server/store/job_store.h"

namespace mg::server {

// For a record found RUNNING at start-up: updates job.crashes from the
// mark at `progress_path`; when it reaches `max_crashes`, makes the record
// FAILED (JOB_ERROR_CRASH_LOOP, "crashed the server N times ...") and
// returns true. Otherwise the caller requeues it.
bool QuarantineIfCrashLoop(JobRecord* record, const std::string& progress_path,
                           int max_crashes, int64_t now_unix_ms);

}  // namespace mg::server
