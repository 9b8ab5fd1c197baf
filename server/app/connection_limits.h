// What one client may hold of the gRPC server itself (issue 25): reply
// size, streams per connection, connection idle time and age, keepalive
// ping abuse and the threads the synchronous server may start. The flags
// and their defaults are in server/config.h; docs/api.md "Connections".
#pragma once

#include <grpcpp/server_builder.h>

#include "server/config.h"

namespace mg::server {

// Bad pings (more often than docs/api.md allows) a client may send before
// the server closes its connection with GOAWAY ENHANCE_YOUR_CALM.
inline constexpr int kMaxPingStrikes = 2;

void ApplyConnectionLimits(const ServerConfig& config,
                           grpc::ServerBuilder* builder);

}  // namespace mg::server
