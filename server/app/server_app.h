// Wires mgserver together: store, scheduler, gRPC service (+ health and
// reflection), HTTP endpoints, retention; runs until SIGINT/SIGTERM.
#pragma once

#include "server/config.h"

namespace mg::server {

// Blocks SIGINT/SIGTERM in the calling thread; call before any thread starts
// so every thread inherits the mask and RunServer can sigwait for them.
void BlockShutdownSignals();

// Returns the process exit code.
int RunServer(const ServerConfig& config);

}  // namespace mg::server
