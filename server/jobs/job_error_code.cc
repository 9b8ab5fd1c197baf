#include "server/jobs/job_error_code.h"

namespace mg::server {

pb::JobErrorCode JobErrorCodeFor(const Status& status,
                                 const std::string& failed_stage,
                                 bool model_missing) {
  if (model_missing) return pb::JOB_ERROR_MODEL_UNAVAILABLE;
  switch (status.code()) {
    case StatusCode::kResourceExhausted:
      return pb::JOB_ERROR_RESOURCE_EXHAUSTED;
    case StatusCode::kAborted:  // the fit loop's non-finite loss or gradient
      return pb::JOB_ERROR_NUMERICAL;
    default:
      break;
  }
  if (failed_stage == "register") return pb::JOB_ERROR_REGISTRATION;
  switch (status.code()) {
    case StatusCode::kInvalidArgument:
    case StatusCode::kOutOfRange:
    case StatusCode::kNotFound:
    case StatusCode::kDataLoss:
    case StatusCode::kFailedPrecondition:
      return pb::JOB_ERROR_INVALID_INPUT;
    default:
      return pb::JOB_ERROR_INTERNAL;
  }
}

}  // namespace mg::server
