#include "server/jobs/quarantine.h"

#include "server/jobs/progress_mark.h"

namespace mg::server {

bool QuarantineIfCrashLoop(JobRecord* r, const std::string& progress_path,
                           int max_crashes, int64_t now_unix_ms) {
  const ProgressMark mark = ReadProgressMark(progress_path);
  r->job.set_crashes(Advanced(mark) ? 0 : r->job.crashes() + 1);
  if (r->job.crashes() < max_crashes) return false;
  r->job.set_state(pb::FAILED);
  r->job.set_error_code(pb::JOB_ERROR_CRASH_LOOP);
  r->job.set_error("crashed the server " + std::to_string(r->job.crashes()) +
                   " times without progress (the process died while it ran, " +
                   "--max-crashes " + std::to_string(max_crashes) +
                   "); quarantined instead of running again");
  r->job.set_finished_unix_ms(now_unix_ms);
  return true;
}

}  // namespace mg::server
