// Admission by cost: a job is accepted only when its configured caps hold
// and its estimated peak memory (core/engine/cost_model.h) fits the memory
// a job may use; otherwise RESOURCE_EXHAUSTED names the option and the
// limit. Submit checks it before accepting, workers again before starting.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/engine/cost_model.h"
#include "core/engine/model.h"
#include "core/engine/status.h"
#include "materialgan/v1/materialgan.pb.h"
#include "server/config.h"
#include "server/upload/image_header.h"
#include "server/util/job_memory.h"

namespace mg::server {

namespace pb = ::materialgan::v1;

struct AdmissionLimits {
  int64_t max_job_memory = 0;  // bytes of estimated peak per job
  // Bytes of the fit's tensors per job on a GPU (CostEstimate::fit_bytes);
  // 0: jobs run on the host, and max_job_memory prices the whole peak.
  int64_t max_job_device_memory = 0;
  int limit_iterations = 0;        // main, max and refine steps; 0: no cap
  int limit_resolution = 0;        // working and refine sides; 0: no cap
  double limit_time_budget_s = 0;  // options.time_budget_s; 0: no cap
  // What a job asking no time budget (0) runs under; 0: the cap.
  double default_time_budget_s = 0;
};

// The limits of `config` (its --max-job-memory is set by then; a CUDA
// server's --max-job-device-memory defaults to DefaultJobDeviceMemoryBytes,
// server/util/job_memory.h).
AdmissionLimits AdmissionLimitsFor(const ServerConfig& config);

// What the estimate needs of the capture. Raw photos are counted at the
// largest crop registration makes.
struct CaptureShape {
  int64_t views = 0;
  int64_t photo_side = 0;
  // The peak while its photos are decoded (DecodeBytes), priced from their
  // headers before any pixel is decoded; 0: not known.
  int64_t decode_bytes = 0;
  std::string largest_photo = "";  // the file that sets it
};
inline constexpr int64_t kMaxRegisteredSide = 2048;  // register.h

// One photo while it decodes: the 8- or 16-bit BGR image twice (the EXIF
// orientation may rotate a copy; core/io/cv_tensor.cc splits it into
// planes) and its one float copy (core/io/cv_tensor.cc).
int64_t PhotoDecodeBytes(const ImageDims& dims);
// A capture's decode peak: photos decode one at a time; registration
// (raw photos) also keeps every photo's 8-bit grey copy while it finds the
// frame (core/io/registration/register.cc).
int64_t DecodeBytes(const std::vector<ImageDims>& photos, bool raw_photos);

// The shape of an upload in `input_dir` (staged or committed), from the
// record and the photos' headers.
CaptureShape CaptureShapeOf(const pb::Job& job, const std::string& input_dir);

// The estimate for `options` on `shape` (model: the server's, may be null).
CostEstimate EstimateJobCost(const pb::JobOptions& options,
                             const CaptureShape& shape, const Model* model);
// OK, or RESOURCE_EXHAUSTED naming the option over its cap or the memory
// the job would need against `limits.max_job_memory`.
Status Admit(const pb::JobOptions& options, const CaptureShape& shape,
             const Model* model, const AdmissionLimits& limits);

// The wall time a job runs under: options.time_budget_s, or the default
// when it asks none (0); never more than the cap, so that 0 cannot slip
// past it. 0 only when there is neither default nor cap.
double EffectiveTimeBudget(const pb::JobOptions& options,
                           const AdmissionLimits& limits);

// "1.5 GiB".
std::string FormatBytes(double bytes);

}  // namespace mg::server
