// Where a job's files live: DATA/jobs/<id>/{input/,output/,checkpoint}.
#pragma once

#include <string>

namespace mg::server {

struct JobPaths {
  std::string dir, input, output, checkpoint;
};

inline JobPaths PathsFor(const std::string& data_dir, const std::string& id) {
  std::string dir = data_dir + "/jobs/" + id;
  return {dir, dir + "/input", dir + "/output", dir + "/checkpoint.pt"};
}

// Uploads arrive here and are renamed to the job folder once complete, so a
// crash mid-upload leaves nothing that looks like an accepted job.
inline std::string StagingDirFor(const std::string& data_dir,
                                 const std::string& id) {
  return data_dir + "/staging/" + id;
}

}  // namespace mg::server
