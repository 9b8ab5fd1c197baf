// Runs one job's pipeline: decode and validate (or register raw photos) ->
// reconstruct -> write results, reporting stages and steps to `progress`.
#pragma once

#include <functional>
#include <string>

#include "core/engine/model.h"
#include "core/engine/progress.h"
#include "core/engine/status.h"
#include "server/store/job_store.h"

namespace mg::server {

struct JobRunResult {
  std::string summary_json;
  int nonfinite_events = 0;
};

class JobRunner {
 public:
  // `model` may be null (per-pixel jobs only); it outlives the runner.
  JobRunner(std::string data_dir, const Model* model)
      : data_dir_(std::move(data_dir)), model_(model) {}

  // Writes DATA/jobs/<id>/output atomically. CANCELLED when `cancel` fired.
  StatusOr<JobRunResult> Run(const JobRecord& record, ProgressSink* progress,
                             CancelToken* cancel) const;

 private:
  std::string data_dir_;
  const Model* model_;
};

}  // namespace mg::server
