// mgserver configuration: defaults, then a `key = value` file (--config),
// then MG_<NAME> environment variables, then flags.
#pragma once

#include <cstdint>
#include <string>

#include "core/engine/status.h"
#include "generated/version.h"

namespace mg::server {

struct ServerConfig {
  std::string listen = "127.0.0.1:50051";
  std::string data_dir = "./mgserve-data";
  std::string model;                              // empty: per-pixel only
  std::string metrics_listen = "127.0.0.1:9464";  // "off" disables
  std::string tokens_file;                        // empty: no authentication
  int workers = 1;
  int threads_per_worker = 0;  // 0: hardware concurrency / workers
  std::string device = "cpu";  // cpu, cuda (workers over every GPU), cuda:N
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
  // Submissions (issue 12): free-text bounds and upload admission. The
  // defaults admit 16 concurrent uploads of a tenant, 64 in all, holding at
  // most 4 GiB of staging; a stream idle this long is dropped.
  int max_label_bytes = 256;
  int max_idempotency_key_bytes = 128;
  int max_uploads = 64;
  int tenant_max_uploads = 16;
  int64_t max_staging_bytes = int64_t{4} << 30;
  // A tenant's share of staging (issue 25): the others still upload.
  int64_t tenant_max_staging_bytes = int64_t{1} << 30;
  double upload_idle_timeout_s = 60;
  // A WatchJob stream quiet this long gets a heartbeat event (issue 26).
  double watch_heartbeat_s = 20;
  // What a client may hold of the gRPC server (issue 25,
  // server/app/connection_limits.h): reply bytes (ListJobs pages are cut
  // to fit), streams per connection, idle and total connection time (a
  // stream still open at the age gets the grace, then resumes elsewhere),
  // and threads for calls in progress.
  int64_t max_send_message_bytes = int64_t{8} << 20;
  int max_concurrent_streams = 100;
  double max_connection_idle_s = 900;
  double max_connection_age_s = 3600;
  double max_connection_age_grace_s = 300;
  int grpc_max_threads = 512;
  // WatchJob streams open at once (issue 25, server/api/watcher_gate.h).
  int tenant_max_watchers = 64;
  int job_max_watchers = 16;
  // Scale-out (issue 15): "sqlite" (DATA/jobs.db, one server per data
  // folder) or a postgresql:// URL shared by replicas on one data folder.
  std::string store = "sqlite";
  std::string replica;        // empty: host name + process id
  double lease_seconds = 30;  // a replica renews its leases every third
  // PostgreSQL connections for the store's calls (server/store/pg_pool.h),
  // besides one for the metrics leadership and one listening.
  int store_connections = 4;
  // Not ready while a running job is quiet this long (server/app/readiness.h):
  // well above a full-size step or a refinement step at 2048^2.
  double readiness_stall_seconds = 600;
  // How often folders no job needs are removed (server/jobs/orphan_sweep.h);
  // 0: only at start-up.
  double orphan_sweep_s = 600;
  bool shared_store() const { return store != "sqlite"; }
  // Run-side hardening (issue 12): poison-job quarantine and admission by
  // cost (server/jobs/admission.h, progress_mark.h).
  int max_crashes = 3;                 // runs that died without progress
  double checkpoint_seconds = 2;       // progress marks while optimising
  int preview_resolution = 512;        // preview.png and turntable frames
  int64_t max_job_memory = 0;          // bytes; 0: DefaultJobMemoryBytes()
  int64_t max_job_device_memory = 0;   // GPU bytes; 0: a share of the GPU's
  int limit_iterations = 1000000;      // 0: no cap
  int limit_resolution = 4096;         // 0: no cap
  double limit_time_budget_s = 86400;  // 0: no cap
  double default_time_budget_s = 0;    // time_budget_s = 0 jobs; 0: the cap
  std::string version = kVersion;
};

// Parses argv. Returns CANCELLED after printing --help (exit 0); other
// errors name the bad option.
StatusOr<ServerConfig> ParseServerConfig(int argc, char** argv);

// True when `listen` binds only a loopback address.
bool IsLoopbackAddress(const std::string& listen);

}  // namespace mg::server
