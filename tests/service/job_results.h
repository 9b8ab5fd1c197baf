// What a finished job gives back, read through the public API: its event
// stream and its result files, plus the checks on their contents that
// several service tests share.
#pragma once

#include <torch/torch.h>

#include <map>
#include <string>
#include <vector>

#include "tests/service/harness.h"

namespace mg::testing {

// Every event of a job's stream until it ends; `status` receives Finish().
std::vector<pb::JobEvent> WatchAll(pb::MaterialGan::Stub* stub,
                                   const std::string& id,
                                   grpc::Status* status = nullptr,
                                   const std::string& token = "");

// Every result file (relative path -> bytes), through DownloadResults.
grpc::Status DownloadAll(pb::MaterialGan::Stub* stub, const std::string& id,
                         std::map<std::string, std::string>* files,
                         const std::string& token = "");

// Writes `files` under `dir` (relative paths kept).
void WriteFiles(const std::string& dir,
                const std::map<std::string, std::string>& files);

// PROGRESS events of `stage` that count a step (iteration > 0).
std::vector<pb::JobEvent> StepEvents(const std::vector<pb::JobEvent>& events,
                                     const std::string& stage);

// The result's maps: maps.f32 decoded, [1,9,R,R] encoded.
torch::Tensor ResultMaps(const std::string& result_dir);

// RMSE of renders of `maps` under the capture folder's lights against its
// photos (resampled to the maps' size).
double RenderRmse(const torch::Tensor& maps, const std::string& capture_dir);

}  // namespace mg::testing
