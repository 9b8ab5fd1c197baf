// API job options <-> engine options, with the checks that turn an
// impossible request into INVALID_ARGUMENT before a job is accepted.
#pragma once

#include <string>

#include "core/engine/optim/reconstruct.h"
#include "core/engine/status.h"
#include "materialgan/v1/materialgan.pb.h"

namespace mg::server {

namespace pb = ::materialgan::v1;

Status ValidateJobOptions(const pb::JobOptions& options);
// Fills the unspecified enums with the server defaults.
pb::JobOptions NormalizeJobOptions(pb::JobOptions options);
ReconstructOptions ToReconstructOptions(const pb::JobOptions& options);
bool NeedsModel(const pb::JobOptions& options);

// Names used on the command line and in logs: "perpixel", "materialgan".
std::string MethodName(pb::Method method);
std::string StateName(pb::JobState state);  // "QUEUED", ...

}  // namespace mg::server
