// Admission by cost: a job is accepted only when its configured caps hold
// and its estimated peak memory (core/engine/cost_model.h) fits the memory
// a job may use; otherwise RESOURCE_EXHAUSTED names the option and the
// limit. Submit checks it before accepting, workers again before starting.
#pragma once

#include <cstdint>
#include <string>

#include "core/engine/cost_model.h"
#include "core/engine/model.h"
#include "core/engine/status.h"
#include "materialgan/v1/materialgan.pb.h"
#include "server/config.h"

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
};

// The limits of `config` (its --max-job-memory is set by then; a CUDA
// server's --max-job-device-memory defaults to DefaultJobDeviceMemoryBytes).
AdmissionLimits AdmissionLimitsFor(const ServerConfig& config);

// What the estimate needs of the capture. Raw photos are counted at the
// largest crop registration makes.
struct CaptureShape {
  int64_t views = 0;
  int64_t photo_side = 0;
};
inline constexpr int64_t kMaxRegisteredSide = 2048;  // register.h

// The shape of a committed job's upload in `input_dir`, from the record and
// the first photo's header.
CaptureShape CaptureShapeOf(const pb::Job& job, const std::string& input_dir);

// The estimate for `options` on `shape` (model: the server's, may be null).
CostEstimate EstimateJobCost(const pb::JobOptions& options,
                             const CaptureShape& shape, const Model* model);
// OK, or RESOURCE_EXHAUSTED naming the option over its cap or the memory
// the job would need against `limits.max_job_memory`.
Status Admit(const pb::JobOptions& options, const CaptureShape& shape,
             const Model* model, const AdmissionLimits& limits);

// The default --max-job-memory: a safe share of the least of the cgroup's
// memory limit, the address space left under RLIMIT_AS and physical RAM
// (LibTorch threads and glibc arenas reserve address space beyond what is
// resident; the share leaves room for that), split between `workers`, so
// that jobs running at once fit together.
int64_t DefaultJobMemoryBytes(int workers);

// The default --max-job-device-memory of a server on `device` (cuda,
// cuda:N) with `workers`: the safe share of the smallest GPU's memory, split
// between the workers that share a GPU. 0 for the CPU, or when LibTorch
// cannot tell the GPU's memory.
int64_t DefaultJobDeviceMemoryBytes(const std::string& device, int workers);

// "1.5 GiB".
std::string FormatBytes(double bytes);

}  // namespace mg::server
