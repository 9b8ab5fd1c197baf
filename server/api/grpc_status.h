// mg::Status <-> grpc::Status: the codes share their numbering.
#pragma once

#include <grpcpp/support/status.h>

#include "core/engine/status.h"

namespace mg::server {

inline grpc::Status ToGrpc(const Status& s) {
  if (s.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(s.code()), s.message());
}

}  // namespace mg::server
