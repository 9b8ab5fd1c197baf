// API job options <-> engine options, with the checks that turn an
// impossible request into INVALID_ARGUMENT before a job is accepted.
#pragma once

#include <string>

#include "core/engine/optim/reconstruct.h"
#include "core/io/registration/register.h"
#include "core/engine/status.h"
#include "materialgan/v1/materialgan.pb.h"

namespace mg::server {

namespace pb = ::materialgan::v1;

// The bounds ValidateJobOptions enforces (GetServerInfo reports them).
inline constexpr int kMaxIterations = 1'000'000;
inline constexpr int kMinResolution = 8;  // resolutions: powers of two
inline constexpr int kMaxResolution = 8192;
// A 512^2 frame costs about 4 s of CPU (docs/maps.md): 120 frames, 8 min.
inline constexpr int kMaxTurntableFrames = 120;

Status ValidateJobOptions(const pb::JobOptions& options);
// The checks that need the capture: the submit path runs them on the upload
// (views = photos sent) and JobRunner again on the capture it optimises
// (views = photos registered), so both refuse the same jobs.
Status ValidateJobForCapture(const pb::JobOptions& options, int64_t views);
// What registration runs with for these raw photos (submit checks it with
// ValidateRegistrationOptions; JobRunner registers with it).
RegistrationOptions RegistrationOptionsFor(const pb::RawPhotos& raw);
// Fills the unspecified enums with the server defaults.
pb::JobOptions NormalizeJobOptions(pb::JobOptions options);
ReconstructOptions ToReconstructOptions(const pb::JobOptions& options);
bool NeedsModel(const pb::JobOptions& options);

// Names used on the command line and in logs: "perpixel", "materialgan".
std::string MethodName(pb::Method method);
std::string StateName(pb::JobState state);  // "QUEUED", ...

}  // namespace mg::server
