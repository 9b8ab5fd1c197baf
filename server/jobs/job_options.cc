#include "server/jobs/job_options.h"

#include <cmath>

#include "server/util/error_reason.h"

namespace mg::server {

namespace {
bool PowerOfTwo(int v) { return v > 0 && (v & (v - 1)) == 0; }
}  // namespace

Status ValidateJobOptions(const pb::JobOptions& o) {
  if (!pb::Method_IsValid(o.method())) {
    return FieldError("options.method", "options.method: unknown value " +
                                            std::to_string(o.method()));
  }
  if (!pb::InitMode_IsValid(o.init())) {
    return FieldError("options.init", "options.init: unknown value " +
                                          std::to_string(o.init()));
  }
  if (o.iterations() < 0 || o.iterations() > kMaxIterations) {
    return FieldError(
        "options.iterations",
        "options.iterations must be in [0, " + std::to_string(kMaxIterations) +
            "] (0 = adaptive), got " + std::to_string(o.iterations()));
  }
  if (o.max_iterations() < 0 || o.max_iterations() > kMaxIterations) {
    return FieldError("options.max_iterations",
                      "options.max_iterations must be in [0, " +
                          std::to_string(kMaxIterations) + "]");
  }
  if (o.refine_iterations() < 0 || o.refine_iterations() > kMaxIterations) {
    return FieldError("options.refine_iterations",
                      "options.refine_iterations must be >= 0");
  }
  if (!(o.time_budget_s() >= 0) || !std::isfinite(o.time_budget_s())) {
    return FieldError("options.time_budget_s",
                      "options.time_budget_s must be a finite number >= 0");
  }
  if (o.working_resolution() != 0 &&
      (!PowerOfTwo(o.working_resolution()) ||
       o.working_resolution() < kMinResolution ||
       o.working_resolution() > kMaxResolution)) {
    return FieldError(
        "options.working_resolution",
        "options.working_resolution must be a power of two in [8, 8192], "
        "got " +
            std::to_string(o.working_resolution()));
  }
  // [0] alone asks for no refinement; empty = up to the photos' size.
  const bool no_refinement =
      o.refine_resolutions_size() == 1 && o.refine_resolutions(0) == 0;
  int previous = 0;
  for (int r : o.refine_resolutions()) {
    if (no_refinement) break;
    if (!PowerOfTwo(r) || r <= previous || r > kMaxResolution) {
      return FieldError(
          "options.refine_resolutions",
          "options.refine_resolutions must be ascending powers of two up to "
          "8192 (or [0] for none), got " +
              std::to_string(r));
    }
    previous = r;
  }
  if (o.holdout() < 0) {
    return FieldError("options.holdout", "options.holdout must be >= 0");
  }
  if (o.turntable_frames() < 0 || o.turntable_frames() > kMaxTurntableFrames) {
    return FieldError("options.turntable_frames",
                      "options.turntable_frames must be in [0, " +
                          std::to_string(kMaxTurntableFrames) + "]");
  }
  return OkStatus();
}

Status ValidateJobForCapture(const pb::JobOptions& o, int64_t views) {
  if (o.holdout() >= views) {
    return FieldError("options.holdout",
                      "options.holdout " + std::to_string(o.holdout()) +
                          " must leave at least one of the " +
                          std::to_string(views) + " photos to fit");
  }
  return OkStatus();
}

RegistrationOptions RegistrationOptionsFor(const pb::RawPhotos& raw) {
  RegistrationOptions r;
  r.size_cm = raw.frame_size_cm();
  r.depth_cm = raw.frame_depth_cm();
  return r;
}

pb::JobOptions NormalizeJobOptions(pb::JobOptions o) {
  if (o.method() == pb::METHOD_UNSPECIFIED) o.set_method(pb::MATERIALGAN);
  if (o.init() == pb::INIT_MODE_UNSPECIFIED) o.set_init(pb::ADAPTIVE);
  return o;
}

bool NeedsModel(const pb::JobOptions& o) {
  return NormalizeJobOptions(o).method() == pb::MATERIALGAN;
}

ReconstructOptions ToReconstructOptions(const pb::JobOptions& in) {
  pb::JobOptions o = NormalizeJobOptions(in);
  ReconstructOptions r;
  r.method =
      o.method() == pb::PERPIXEL ? Method::kPerPixel : Method::kMaterialGan;
  switch (o.init()) {
    case pb::PAPER:
      r.init = InitMode::kPaper;
      break;
    case pb::PUBLIC:
      r.init = InitMode::kPublic;
      break;
    case pb::MEAN:
      r.init = InitMode::kMean;
      break;
    case pb::SPECULAR:
      r.init = InitMode::kSpecular;
      break;
    case pb::RANDOM:
      r.init = InitMode::kRandom;
      break;
    case pb::CONST:
      r.init = InitMode::kConst;
      break;
    default:
      r.init = InitMode::kAdaptive;
      break;
  }
  r.iterations = o.iterations();
  if (o.iterations() > 0) {
    // A fixed budget also bounds the adaptive limits the engine checks.
    r.min_iterations = std::min(r.min_iterations, o.iterations());
    r.max_iterations = std::max(r.max_iterations, o.iterations());
  }
  if (o.max_iterations() > 0) r.max_iterations = o.max_iterations();
  r.time_budget_s = o.time_budget_s();
  if (o.working_resolution() > 0) {
    r.working_resolution = o.working_resolution();
  }
  r.refine_resolutions.assign(o.refine_resolutions().begin(),
                              o.refine_resolutions().end());
  if (o.refine_iterations() > 0) r.refine_iterations = o.refine_iterations();
  r.holdout = o.holdout();
  r.seed = o.seed();
  return r;
}

std::string MethodName(pb::Method method) {
  return method == pb::PERPIXEL ? "perpixel" : "materialgan";
}

std::string StateName(pb::JobState state) { return pb::JobState_Name(state); }

}  // namespace mg::server
