#include "server/jobs/admission.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "server/jobs/job_options.h"
#include "server/upload/image_header.h"
#include "server/util/error_reason.h"
#include "server/util/job_memory.h"

namespace mg::server {

namespace fs = std::filesystem;

namespace {

Status OverCap(const std::string& option, int64_t value, int64_t cap,
               const std::string& flag) {
  ErrorMetadata metadata = LimitMetadata(flag, cap, value);
  metadata.emplace_back("field", "options." + option);
  return Refusal(Reason::kOptionOverLimit,
                 "options." + option + " " + std::to_string(value) +
                     " is over this server's limit " + std::to_string(cap) +
                     " (" + flag + ")",
                 std::move(metadata));
}

// RESOURCE_EXHAUSTED: the job would need `need` bytes (`what`) over
// `limit`, which `flag` sets.
Status MemoryRefusal(int64_t need, const std::string& what,
                     const CostEstimate& cost, const CaptureShape& shape,
                     int64_t limit, const std::string& flag) {
  return Refusal(
      Reason::kJobMemory,
      "the job would need about " + FormatBytes(need) + " " + what +
          " (stage " + cost.peak_stage + ", " + std::to_string(shape.views) +
          " views" +
          (shape.photo_side > 0
               ? " of " + std::to_string(shape.photo_side) + " px"
               : "") +
          "; options.working_resolution and options.refine_resolutions "
          "set it), over this server's limit of " +
          FormatBytes(limit) + " per job (" + flag + "); use lower resolutions",
      LimitMetadata(flag, limit, need));
}

}  // namespace

std::string FormatBytes(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.1f GiB", bytes / (1 << 30));
  return buf;
}

AdmissionLimits AdmissionLimitsFor(const ServerConfig& c) {
  AdmissionLimits limits;
  limits.max_job_memory = c.max_job_memory;
  limits.max_job_device_memory =
      c.max_job_device_memory > 0
          ? c.max_job_device_memory
          : DefaultJobDeviceMemoryBytes(c.device, c.workers);
  limits.limit_iterations = c.limit_iterations;
  limits.limit_resolution = c.limit_resolution;
  limits.limit_time_budget_s = c.limit_time_budget_s;
  limits.default_time_budget_s = c.default_time_budget_s;
  return limits;
}

double EffectiveTimeBudget(const pb::JobOptions& options,
                           const AdmissionLimits& limits) {
  const double asked = options.time_budget_s() > 0
                           ? options.time_budget_s()
                           : limits.default_time_budget_s;
  const double cap = limits.limit_time_budget_s;
  if (cap > 0 && (asked <= 0 || asked > cap)) return cap;
  return asked;
}

int64_t PhotoDecodeBytes(const ImageDims& dims) {
  constexpr int64_t kChannels = 3, kFloatBytes = 4;
  return dims.width * dims.height *
         (2 * kChannels * dims.bytes_per_sample + kChannels * kFloatBytes);
}

int64_t DecodeBytes(const std::vector<ImageDims>& photos, bool raw_photos) {
  int64_t largest = 0, greys = 0;
  for (const ImageDims& d : photos) {
    largest = std::max(largest, PhotoDecodeBytes(d));
    greys += d.width * d.height;
  }
  return largest + (raw_photos ? greys : 0);
}

CaptureShape CaptureShapeOf(const pb::Job& job, const std::string& input_dir) {
  CaptureShape shape;
  shape.views = job.num_images();
  std::vector<std::string> photos;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(input_dir, ec)) {
    if (HasImageExtension(entry.path().filename().string())) {
      photos.push_back(entry.path().string());
    }
  }
  std::sort(photos.begin(), photos.end());
  std::vector<ImageDims> dims;
  int64_t largest = -1;
  for (const std::string& photo : photos) {
    auto d = ReadImageDims(photo);
    if (!d.ok()) continue;  // the upload's own checks name it
    dims.push_back(*d);
    if (const int64_t bytes = PhotoDecodeBytes(*d); bytes > largest) {
      largest = bytes;
      shape.largest_photo = fs::path(photo).filename().string();
    }
  }
  shape.decode_bytes = DecodeBytes(dims, job.raw_photos());
  if (job.raw_photos()) {
    shape.photo_side = kMaxRegisteredSide;
  } else if (!dims.empty()) {
    shape.photo_side = std::max(dims.front().width, dims.front().height);
  }
  return shape;
}

CostEstimate EstimateJobCost(const pb::JobOptions& options,
                             const CaptureShape& shape, const Model* model) {
  const ReconstructOptions engine = ToReconstructOptions(options);
  CostInput in;
  in.views = shape.views;
  in.fit_views = std::max<int64_t>(1, shape.views - engine.holdout);
  in.photo_side = shape.photo_side;
  const Model* latent = NeedsModel(options) ? model : nullptr;
  in.stages = StagesFor(engine, latent, in.fit_views, shape.photo_side);
  if (latent && latent->generator) {
    in.generator = &latent->generator->architecture();
  }
  return EstimateCost(in);
}

Status Admit(const pb::JobOptions& options, const CaptureShape& shape,
             const Model* model, const AdmissionLimits& limits) {
  const int64_t iteration_cap = limits.limit_iterations;
  if (iteration_cap > 0) {
    for (const auto& [name, value] :
         {std::pair<const char*, int>{"iterations", options.iterations()},
          {"max_iterations", options.max_iterations()},
          {"refine_iterations", options.refine_iterations()}}) {
      if (value > iteration_cap) {
        return OverCap(name, value, iteration_cap, "--limit-iterations");
      }
    }
  }
  if (limits.limit_resolution > 0) {
    if (options.working_resolution() > limits.limit_resolution) {
      return OverCap("working_resolution", options.working_resolution(),
                     limits.limit_resolution, "--limit-resolution");
    }
    for (int r : options.refine_resolutions()) {
      if (r > limits.limit_resolution) {
        return OverCap("refine_resolutions", r, limits.limit_resolution,
                       "--limit-resolution");
      }
    }
  }
  if (limits.limit_time_budget_s > 0 &&
      options.time_budget_s() > limits.limit_time_budget_s) {
    return Refusal(Reason::kOptionOverLimit,
                   "options.time_budget_s " +
                       std::to_string(options.time_budget_s()) +
                       " is over this server's limit " +
                       std::to_string(limits.limit_time_budget_s) +
                       " s (--limit-time-budget)",
                   {{"limit", "--limit-time-budget"},
                    {"limit_value", std::to_string(limits.limit_time_budget_s)},
                    {"value", std::to_string(options.time_budget_s())},
                    {"field", "options.time_budget_s"}});
  }
  // Decoding comes first and ends before the fit: priced on its own.
  if (limits.max_job_memory > 0 && shape.decode_bytes > limits.max_job_memory) {
    return Refusal(
        Reason::kJobMemory,
        "decoding photo " + shape.largest_photo + " would need about " +
            FormatBytes(shape.decode_bytes) +
            " (its width x height x depth, from its header), over this "
            "server's limit of " +
            FormatBytes(limits.max_job_memory) +
            " per job (--max-job-memory); send smaller photos",
        LimitMetadata("--max-job-memory", limits.max_job_memory,
                      shape.decode_bytes));
  }
  const CostEstimate cost = EstimateJobCost(options, shape, model);
  const bool on_device = limits.max_job_device_memory > 0;
  if (on_device && cost.fit_bytes > limits.max_job_device_memory) {
    return MemoryRefusal(cost.fit_bytes, "of GPU memory for its fit", cost,
                         shape, limits.max_job_device_memory,
                         "--max-job-device-memory");
  }
  // On a GPU the fit's tensors leave the host: it holds the rest.
  const int64_t host_bytes =
      on_device ? cost.peak_bytes - cost.fit_bytes : cost.peak_bytes;
  if (limits.max_job_memory > 0 && host_bytes > limits.max_job_memory) {
    return MemoryRefusal(
        host_bytes, on_device ? "of host memory" : "of memory at its peak",
        cost, shape, limits.max_job_memory, "--max-job-memory");
  }
  return OkStatus();
}

}  // namespace mg::server
