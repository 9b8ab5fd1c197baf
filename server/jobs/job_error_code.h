// Job.error_code for a job that FAILED: the machine-readable kind of the
// engine's or the registration's status (docs/api.md has the table).
#pragma once

#include <string>

#include "core/engine/status.h"
#include "materialgan/v1/materialgan.pb.h"

namespace mg::server {

namespace pb = ::materialgan::v1;

// failed_stage: the progress stage the run was in when it failed ("register"
// for raw photos that could not be registered); model_missing: the job's
// method needs a model this server has not loaded.
pb::JobErrorCode JobErrorCodeFor(const Status& status,
                                 const std::string& failed_stage,
                                 bool model_missing);

}  // namespace mg::server
