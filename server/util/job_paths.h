// Where a job's files live: DATA/jobs/<id>/{input/,output/,attempts/<n>/}.
// output/ holds only results that a fenced commit promoted
// (server/jobs/attempt_files.h).
#pragma once

#include <string>

namespace mg::server {

struct JobPaths {
  std::string dir, input, output, attempts;
};

inline JobPaths PathsFor(const std::string& data_dir, const std::string& id) {
  std::string dir = data_dir + "/jobs/" + id;
  return {dir, dir + "/input", dir + "/output", dir + "/attempts"};
}

// One attempt's working folder, DATA/jobs/<id>/attempts/<n>/: the run of
// attempt n keeps its engine checkpoints, its progress mark
// (progress_mark.h) and its results there, so that a run which lost its
// lease never writes where a newer attempt works. Attempt 0 is the job
// folder itself, where servers before attempt folders kept a job's
// checkpoint and mark: a job queued by one resumes from them.
struct AttemptPaths {
  std::string dir, checkpoint, progress, output;
};

inline AttemptPaths AttemptPathsFor(const std::string& data_dir,
                                    const std::string& id, int attempt) {
  const JobPaths job = PathsFor(data_dir, id);
  std::string dir =
      attempt == 0 ? job.dir : job.attempts + "/" + std::to_string(attempt);
  return {dir, dir + "/checkpoint.pt", dir + "/progress", dir + "/output"};
}

// Uploads arrive here and are renamed to the job folder once complete, so a
// crash mid-upload leaves nothing that looks like an accepted job.
// With a shared store (many replicas on one data folder) each replica
// stages under its own name, so a starting replica clears only its own.
inline std::string StagingRoot(const std::string& data_dir,
                               const std::string& replica = "") {
  return data_dir + "/staging" + (replica.empty() ? "" : "/" + replica);
}
inline std::string StagingDirFor(const std::string& data_dir,
                                 const std::string& id,
                                 const std::string& replica = "") {
  return StagingRoot(data_dir, replica) + "/" + id;
}

}  // namespace mg::server
