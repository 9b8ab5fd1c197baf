#include "server/jobs/job_runner.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>

#include "core/engine/optim/reconstruct.h"
#include "core/io/capture_io.h"
#include "core/io/registration/register.h"
#include "core/io/result_writer.h"
#include "server/jobs/job_options.h"
#include "server/jobs/job_paths.h"
#include "server/upload/image_header.h"
#include "server/util/files.h"

namespace mg::server {

namespace fs = std::filesystem;

namespace {

// Announces a server-side stage (decode, register, write) as a progress
// event without iterations.
void Announce(ProgressSink* progress, const std::string& stage,
              const std::string& message = "") {
  ProgressEvent e;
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

StatusOr<JobRunResult> JobRunner::Run(const JobRecord& record,
                                      ProgressSink* progress,
                                      CancelToken* cancel) const {
  const JobPaths paths = PathsFor(data_dir_, record.job.id());
  const pb::JobOptions options = NormalizeJobOptions(record.job.options());
  if (NeedsModel(options) && model_ == nullptr) {
    return FailedPreconditionError(
        "method materialgan needs a model; start mgserver with --model");
  }

  Capture capture;
  std::string registration_report;
  if (record.job.raw_photos()) {
    Announce(progress, "register");
    RegistrationOptions reg;
    reg.size_cm = record.raw_photos.frame_size_cm();
    reg.depth_cm = record.raw_photos.frame_depth_cm();
    MG_ASSIGN_OR_RETURN(RegistrationResult registered,
                        RegisterPhotos(SortedImages(paths.input), reg));
    capture = std::move(registered.capture);
    registration_report = std::move(registered.report_json);
  } else {
    Announce(progress, "decode");
    MG_ASSIGN_OR_RETURN(capture, LoadCapture(paths.input));
  }
  if (cancel->cancelled()) return CancelledError("cancelled before optimising");

  ReconstructOptions engine = ToReconstructOptions(options);
  engine.checkpoint_path = paths.checkpoint;
  engine.cache_dir = data_dir_ + "/cache";
  MG_RETURN_IF_ERROR(MakeDirs(engine.cache_dir));
  MG_ASSIGN_OR_RETURN(
      ReconstructResult result,
      Reconstruct(capture, NeedsModel(options) ? model_ : nullptr, engine,
                  progress, cancel));
  if (cancel->cancelled()) return CancelledError("cancelled");

  Announce(progress, "write");
  const std::string partial = paths.output + ".partial";
  RemoveTree(partial);
  MG_RETURN_IF_ERROR(WriteReconstruction(result, partial));
  if (!registration_report.empty()) {
    std::ofstream(partial + "/registration.json") << registration_report;
  }
  RemoveTree(paths.output);
  MG_RETURN_IF_ERROR(DurableRename(partial, paths.output));
  std::error_code ec;
  fs::remove(paths.checkpoint, ec);  // the results supersede it
  return JobRunResult{result.summary_json, result.nonfinite_events};
}

}  // namespace mg::server
