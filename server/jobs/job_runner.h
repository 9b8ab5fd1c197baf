// Runs one job's pipeline: decode and validate (or register raw photos) ->
// reconstruct -> write results, reporting stages and steps to `progress`.
#pragma once

#include <torch/types.h>

#include <functional>
#include <mutex>
#include <string>
#include <vector>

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
  // The attempt's progress mark (progress_mark.h) is written after decoding and
  // then every `checkpoint_seconds` of optimisation.
  // preview.png is `preview_resolution` pixels square. A run takes the
  // device of `devices` with the fewest runs on it (workers spread over the
  // GPUs); the model is copied to each device once, here.
  JobRunner(std::string data_dir, const Model* model,
            double checkpoint_seconds = 2, int preview_resolution = 512,
            std::vector<torch::Device> devices = {torch::kCPU});

  // Works in the folder of the record's attempt (AttemptPaths,
  // server/util/job_paths.h), which it has been prepared with
  // (PrepareAttempt), and leaves its results there, durably, for the
  // fenced commit to promote. CANCELLED when `cancel` fired. Never throws: what
  // the pipeline throws comes back as INTERNAL or RESOURCE_EXHAUSTED
  // (core/engine/catch_all.h).
  StatusOr<JobRunResult> Run(const JobRecord& record, ProgressSink* progress,
                             CancelToken* cancel) const;
  const Model* model() const { return model_; }

 private:
  StatusOr<JobRunResult> RunUnguarded(const JobRecord& record, size_t slot,
                                      ProgressSink* progress,
                                      CancelToken* cancel) const;

  // Index into devices_ of the least used device, counted as taken.
  size_t TakeDevice() const;
  void ReturnDevice(size_t slot) const;

  std::string data_dir_;
  const Model* model_;
  double checkpoint_seconds_;
  int preview_resolution_;
  std::vector<torch::Device> devices_;
  std::vector<Model> models_;  // model_ on each device, when there is one
  mutable std::mutex devices_mu_;
  mutable std::vector<int> runs_on_;  // per device
};

}  // namespace mg::server
