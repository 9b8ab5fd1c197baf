#include "server/app/connection_limits.h"

#include <grpcpp/resource_quota.h>

namespace mg::server {

namespace {

int Milliseconds(double seconds) { return static_cast<int>(seconds * 1000); }

}  // namespace

void ApplyConnectionLimits(const ServerConfig& c,
                           grpc::ServerBuilder* builder) {
  builder->SetMaxSendMessageSize(static_cast<int>(c.max_send_message_bytes));
  builder->AddChannelArgument(GRPC_ARG_HTTP2_MAX_PING_STRIKES, kMaxPingStrikes);
  builder->AddChannelArgument(GRPC_ARG_MAX_CONCURRENT_STREAMS,
                              c.max_concurrent_streams);
  builder->AddChannelArgument(GRPC_ARG_MAX_CONNECTION_IDLE_MS,
                              Milliseconds(c.max_connection_idle_s));
  builder->AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_MS,
                              Milliseconds(c.max_connection_age_s));
  builder->AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_GRACE_MS,
                              Milliseconds(c.max_connection_age_grace_s));
  // The synchronous server runs each call on a thread of its own; past the
  // cap a new call is answered RESOURCE_EXHAUSTED instead of a new thread.
  grpc::ResourceQuota quota("mgserver");
  quota.SetMaxThreads(c.grpc_max_threads);
  builder->SetResourceQuota(quota);
}

}  // namespace mg::server
