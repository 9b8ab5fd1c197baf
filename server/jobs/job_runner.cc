#include "server/jobs/job_runner.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <new>
#include <stdexcept>
#include <thread>

#include "core/engine/catch_all.h"
#include "core/engine/optim/reconstruct.h"
#include "core/io/capture_io.h"
#include "core/io/registration/register.h"
#include "core/io/registration/report_json.h"
#include "core/io/relit_preview.h"
#include "core/io/result_writer.h"
#include "server/jobs/job_options.h"
#include "server/jobs/progress_mark.h"
#include "server/jobs/result_summary.h"
#include "server/upload/image_header.h"
#include "server/util/client_names.h"
#include "server/util/files.h"
#include "server/util/job_paths.h"

namespace mg::server {

namespace fs = std::filesystem;

namespace {

// Engine resume checkpoints this often, so that a restarted run gets past
// the furthest progress mark (progress_mark.h) soon.
constexpr int kEngineCheckpointSteps = 10;

// Test hook (tests/service/run_hardening_test.cc): MG_FAULT_INJECTION=throw,
// bad_alloc or cuda_oom makes every job throw after decoding, into the same
// wall a c10::Error (a GPU's c10::OutOfMemoryError among them),
// cv::Exception or std::bad_alloc from the pipeline meets;
// sigkill kills the process there, as the kernel's OOM killer would;
// stall waits there without progress until cancelled, as a wedged worker
// would (tests/service/readiness_test.cc).
void InjectFaultForTests(const CancelToken& cancel) {
  const char* fault = std::getenv("MG_FAULT_INJECTION");
  if (fault == nullptr) return;
  if (std::string(fault) == "stall") {
    while (!cancel.cancelled()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  if (std::string(fault) == "sigkill") std::raise(SIGKILL);
  if (std::string(fault) == "bad_alloc") throw std::bad_alloc();
  if (std::string(fault) == "cuda_oom") {
    const c10::SourceLocation here{__func__, __FILE__,
                                   static_cast<uint32_t>(__LINE__)};
    throw c10::OutOfMemoryError(
        here,
        "CUDA out of memory. Tried to allocate 2.00 GiB (injected fault)");
  }
  if (std::string(fault) == "throw") {
    throw std::out_of_range("stoi (injected fault)");
  }
}

// Announces a server-side stage (decode, register, write) as a progress
// event without iterations.
void Announce(ProgressSink* progress, const std::string& stage,
              const std::string& message = "") {
  ProgressEvent e;
  e.kind = ProgressKind::kStage;
  e.stage = stage;
  e.message = message;
  progress->OnProgress(e);
}

std::vector<std::string> SortedImages(const std::string& dir) {
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    std::string name = entry.path().filename().string();
    if (entry.is_regular_file() && HasImageExtension(name)) {
      files.push_back(entry.path().string());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

JobRunner::JobRunner(std::string data_dir, const Model* model,
                     double checkpoint_seconds, int preview_resolution,
                     std::vector<torch::Device> devices)
    : data_dir_(std::move(data_dir)),
      model_(model),
      checkpoint_seconds_(checkpoint_seconds),
      preview_resolution_(preview_resolution),
      devices_(std::move(devices)),
      runs_on_(devices_.size(), 0) {
  if (model_ == nullptr) return;
  for (const torch::Device& d : devices_) models_.push_back(model_->On(d));
}

size_t JobRunner::TakeDevice() const {
  std::lock_guard<std::mutex> lock(devices_mu_);
  const size_t slot = static_cast<size_t>(
      std::min_element(runs_on_.begin(), runs_on_.end()) - runs_on_.begin());
  ++runs_on_[slot];
  return slot;
}

void JobRunner::ReturnDevice(size_t slot) const {
  std::lock_guard<std::mutex> lock(devices_mu_);
  --runs_on_[slot];
}

StatusOr<JobRunResult> JobRunner::Run(const JobRecord& record,
                                      ProgressSink* progress,
                                      CancelToken* cancel) const {
  const size_t slot = TakeDevice();
  auto result = CatchAll("job " + record.job.id(), [&] {
    return RunUnguarded(record, slot, progress, cancel);
  });
  ReturnDevice(slot);
  if (result.ok()) return result;
  // The job's error names its files as the client sent them.
  const JobPaths paths = PathsFor(data_dir_, record.job.id());
  return WithClientNames(WithClientNames(result.status(), paths.input),
                         paths.dir);
}

StatusOr<JobRunResult> JobRunner::RunUnguarded(const JobRecord& record,
                                               size_t slot, ProgressSink* next,
                                               CancelToken* cancel) const {
  const JobPaths paths = PathsFor(data_dir_, record.job.id());
  // Everything this run writes stays in its attempt's folder until the
  // scheduler's fenced commit promotes the results (attempt_files.h).
  const AttemptPaths work =
      AttemptPathsFor(data_dir_, record.job.id(), record.job.attempts());
  ProgressCheckpoint checkpoint(work.progress, ReadProgressMark(work.progress),
                                checkpoint_seconds_, next);
  ProgressSink* progress = &checkpoint;
  const pb::JobOptions options = NormalizeJobOptions(record.job.options());
  if (NeedsModel(options) && model_ == nullptr) {
    return FailedPreconditionError(
        "method materialgan needs a model; start mgserver with --model");
  }

  Capture capture;
  std::string registration_report;
  std::vector<std::string> warnings;
  if (record.job.raw_photos()) {
    Announce(progress, "register");
    MG_ASSIGN_OR_RETURN(
        RegistrationResult registered,
        RegisterPhotos(SortedImages(paths.input),
                       RegistrationOptionsFor(record.raw_photos)));
    capture = std::move(registered.capture);
    registration_report = std::move(registered.report_json);
    warnings = DroppedPhotoWarnings(registered.reports);
  } else {
    Announce(progress, "decode");
    MG_ASSIGN_OR_RETURN(capture, LoadCapture(paths.input));
    // A capture registered by mgregister may carry its report.json.
    MG_ASSIGN_OR_RETURN(
        std::vector<PhotoReport> reports,
        ReadCaptureRegistrationReport(paths.input, capture.num_views()));
    warnings = DroppedPhotoWarnings(reports);
  }
  if (Status s = checkpoint.Commit(); !s.ok()) {
    spdlog::warn("job {}: {}", record.job.id(), s.ToString());
  }
  InjectFaultForTests(*cancel);
  MG_RETURN_IF_ERROR(ValidateJobForCapture(options, capture.num_views()));
  if (cancel->cancelled()) return CancelledError("cancelled before optimising");

  ReconstructOptions engine = ToReconstructOptions(options);
  engine.device = devices_[slot];
  engine.checkpoint_path = work.checkpoint;
  engine.checkpoint_every = kEngineCheckpointSteps;
  engine.cache_dir = data_dir_ + "/cache";
  MG_RETURN_IF_ERROR(MakeDirs(engine.cache_dir));
  MG_ASSIGN_OR_RETURN(
      ReconstructResult result,
      Reconstruct(capture, NeedsModel(options) ? &models_[slot] : nullptr,
                  engine, progress, cancel));
  if (cancel->cancelled()) return CancelledError("cancelled");

  Announce(progress, "write");
  RemoveTree(work.output);
  MG_RETURN_IF_ERROR(WriteReconstruction(result, work.output));
  // preview.png (and turntable.mp4 when asked): docs/maps.md.
  MG_RETURN_IF_ERROR(WriteRelitPreview(result.maps.to(engine.device),
                                       work.output, options.turntable_frames(),
                                       preview_resolution_));
  if (!registration_report.empty()) {
    std::ofstream(work.output + "/registration.json") << registration_report;
  }
  // On disk before the promotion's rename, which precedes SUCCEEDED.
  MG_RETURN_IF_ERROR(SyncTree(work.output));
  return JobRunResult{
      AnnotateSummary(result.summary_json, work.output, warnings),
      result.nonfinite_events};
}

}  // namespace mg::server
