#include "server/api/grpc_status.h"

#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "server/util/error_reason.h"

namespace mg::server {

grpc::Status ToGrpc(const Status& s) {
  if (s.ok()) return grpc::Status::OK;
  const ErrorDetail detail = DetailOf(s);
  const ReasonInfo& reason = InfoOf(detail.reason);
  google::rpc::Status status;
  status.set_code(static_cast<int>(s.code()));
  status.set_message(HumanMessage(s));
  google::rpc::ErrorInfo info;
  info.set_reason(reason.name);
  info.set_domain(kErrorDomain);
  for (const auto& [key, value] : detail.metadata) {
    (*info.mutable_metadata())[key] = value;
  }
  status.add_details()->PackFrom(info);
  if (reason.retry_after_s > 0) {
    google::rpc::RetryInfo retry;
    retry.mutable_retry_delay()->set_seconds(reason.retry_after_s);
    status.add_details()->PackFrom(retry);
  }
  if (!detail.violations.empty()) {
    google::rpc::BadRequest bad;
    for (const FieldViolation& v : detail.violations) {
      google::rpc::BadRequest::FieldViolation* f = bad.add_field_violations();
      f->set_field(v.field);
      f->set_description(v.description.empty() ? status.message()
                                               : v.description);
    }
    status.add_details()->PackFrom(bad);
  }
  return grpc::Status(static_cast<grpc::StatusCode>(s.code()), status.message(),
                      status.SerializeAsString());
}

}  // namespace mg::server
