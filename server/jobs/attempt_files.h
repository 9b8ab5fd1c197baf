// The files of a job's attempts (AttemptPaths, server/util/job_paths.h): a
// run works in its attempt's folder, resumes from what the newest earlier
// attempt left, and its results reach the job's output/ only inside the
// fenced commit (JobStore::Update's before_commit). A run that lost its
// lease touches neither a newer attempt's files nor a finished job's.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "core/engine/status.h"
#include "server/store/job_store.h"

namespace mg::server {

// The newest of attempts `attempt`, `attempt` - 1, ..., 0 that marked its
// start (has a progress mark); nullopt when none did.
std::optional<int> NewestStartedAttempt(const std::string& data_dir,
                                        const std::string& id, int attempt);

// Makes attempt `attempt`'s folder and hands it what the newest earlier
// started attempt left: its checkpoints as hard links (a stale run still
// going replaces its own files by rename, never these) and its progress
// mark, which then records this run's start (BeginRun, progress_mark.h).
// NOT_FOUND when the job's folder is gone (deleted meanwhile): it is never
// made again.
Status PrepareAttempt(const std::string& data_dir, const std::string& id,
                      int attempt);

// Moves the attempt's output/ to the job's, replacing what a promotion
// whose commit then failed left there. Call it only inside the fenced
// commit of that attempt.
Status PromoteOutput(const std::string& data_dir, const std::string& id,
                     int attempt);

// The bytes the job keeps once `attempt`'s output is promoted (0: none
// is) and the attempt folders are gone: JobRecord::stored_bytes of the
// commit that ends the job.
int64_t BytesAfterCommit(const std::string& data_dir, const std::string& id,
                         int attempt);

// Removes every attempt folder of a job, and the checkpoints and mark of
// attempt 0: once the job has ended nothing resumes from them.
void RemoveAttempts(const std::string& data_dir, const std::string& id);

// Removes the attempt folders of `r` that nothing resumes from: all once
// the job has ended, else those older than its newest started attempt.
// Returns how many it removed.
int RemoveSupersededAttempts(const std::string& data_dir, const JobRecord& r);

// What a run that lost its lease leaves when it ends, by what `store` says
// of the job now: nothing of the job when it is gone (deleted through any
// replica); its own folder only when nothing can resume from it any more
// (the job ended, or a newer attempt has started); else everything, for
// the next attempt to resume from.
void EndStaleAttempt(JobStore* store, const std::string& data_dir,
                     const std::string& id, int attempt);

}  // namespace mg::server
