// Where a job's files live: DATA/jobs/<id>/{input/,output/,checkpoint,
// progress (progress_mark.h)}.
#pragma once

#include <string>

namespace mg::server {

struct JobPaths {
  std::string dir, input, output, checkpoint, progress;
};

inline JobPaths PathsFor(const std::string& data_dir, const std::string& id) {
  std::string dir = data_dir + "/jobs/" + id;
  return {dir, dir + "/input", dir + "/output", dir + "/checkpoint.pt",
          dir + "/progress"};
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
