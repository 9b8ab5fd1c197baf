// WatchJob that survives a broken stream: after UNAVAILABLE (a server
// restart, a dropped connection) it reconnects with after_seq set to the
// last event it got, so no event arrives twice.
#pragma once

#include <functional>
#include <string>

#include "client/connection.h"
#include "materialgan/v1/materialgan.pb.h"

namespace mg::client {

namespace pb = ::materialgan::v1;

// Calls `on_event` for each event of job `id` until the stream ends; the
// status of the last attempt.
grpc::Status WatchResuming(
    const Connection& c, const std::string& id,
    const std::function<void(const pb::JobEvent&)>& on_event);

}  // namespace mg::client
