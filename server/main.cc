// mgserver: the MaterialGAN reconstruction service (see server/README.md).
#include <iostream>

#include "server/app/server_app.h"
#include "server/config.h"

int main(int argc, char** argv) {
  mg::server::BlockShutdownSignals();
  auto config = mg::server::ParseServerConfig(argc, argv);
  if (!config.ok()) {
    if (config.status().code() == mg::StatusCode::kCancelled) return 0;
    std::cerr << "mgserver: " << config.status().message() << "\n";
    return 2;
  }
  return mg::server::RunServer(*config);
}
