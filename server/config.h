// mgserver configuration: defaults, then a `key = value` file (--config),
// then MG_<NAME> environment variables, then flags.
#pragma once

#include <cstdint>
#include <string>

#include "core/engine/status.h"

namespace mg::server {

struct ServerConfig {
  std::string listen = "127.0.0.1:50051";
  std::string data_dir = "./mgserve-data";
  std::string model;                              // empty: per-pixel only
  std::string metrics_listen = "127.0.0.1:9464";  // "off" disables
  std::string tokens_file;                        // empty: no authentication
  int workers = 1;
  int threads_per_worker = 0;  // 0: hardware concurrency / workers
  int queue_limit = 64;        // queued jobs, all tenants
  int max_images = 64;
  int64_t max_upload_bytes = int64_t{512} << 20;
  int64_t max_pixels = 50'000'000;  // per image
  double retention_hours = 168;
  std::string tls_cert, tls_key;
  bool log_json = false;
  // Beyond the shared contract:
  int tenant_max_queued = 32;    // 0: no per-tenant limit
  int64_t tenant_max_bytes = 0;  // stored input+output; 0: no limit
  double shutdown_grace_s = 5;   // let running jobs finish on SIGTERM
  std::string version = "0.1.0";
};

// Parses argv. Returns CANCELLED after printing --help (exit 0); other
// errors name the bad option.
StatusOr<ServerConfig> ParseServerConfig(int argc, char** argv);

// True when `listen` binds only a loopback address.
bool IsLoopbackAddress(const std::string& listen);

}  // namespace mg::server
