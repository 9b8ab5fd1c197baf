#include "server/config.h"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <thread>

#include "core/engine/device.h"
#include "server/util/job_memory.h"

namespace mg::server {

namespace {

// A reply must hold a DownloadResults chunk (1 MiB) and a full Job; gRPC
// counts message sizes in an int; connection times go to gRPC in int
// milliseconds.
constexpr int64_t kMinSendMessageBytes = int64_t{2} << 20;
constexpr int64_t kMaxMessageBytes = int64_t{1} << 30;
constexpr double kMaxConnectionSeconds = 2e6;
// The health service, a watcher and an upload at once, with room.
constexpr int kMinGrpcThreads = 16;

// Every option is reachable as --name, as `name = value` in the config file
// and as MG_NAME (upper case, dashes to underscores) in the environment.
template <typename T>
CLI::Option* Add(CLI::App& app, const std::string& name, T& value,
                 const std::string& help) {
  std::string env = "MG_" + name;
  for (char& c : env) c = c == '-' ? '_' : static_cast<char>(toupper(c));
  return app.add_option("--" + name, value, help)
      ->envname(env)
      ->capture_default_str();
}

}  // namespace

StatusOr<ServerConfig> ParseServerConfig(int argc, char** argv) {
  ServerConfig c;
  CLI::App app{"mgserver: the MaterialGAN reconstruction service"};
  app.set_config("--config", "", "key = value file with the options below");
  Add(app, "listen", c.listen, "gRPC address HOST:PORT");
  Add(app, "data", c.data_dir, "data directory (jobs.db, jobs/, cache/)");
  Add(app, "model", c.model,
      "model directory or generator .pth (needed for method materialgan)");
  Add(app, "metrics-listen", c.metrics_listen,
      "HTTP address for /metrics /healthz /readyz, or off");
  Add(app, "tokens", c.tokens_file,
      "file of `TOKEN TENANT` lines; absent = no authentication");
  Add(app, "workers", c.workers, "jobs run at once")->check(CLI::Range(1, 256));
  Add(app, "device", c.device,
      "cpu, cuda (workers spread over every visible GPU) or cuda:N");
  Add(app, "threads-per-worker", c.threads_per_worker,
      "LibTorch threads per worker (0: hardware threads / workers)")
      ->check(CLI::Range(0, 1024));
  Add(app, "queue-limit", c.queue_limit,
      "queued jobs before RESOURCE_EXHAUSTED")
      ->check(CLI::Range(1, 1000000));
  Add(app, "max-images", c.max_images, "images per job")
      ->check(CLI::Range(1, 100000));
  Add(app, "max-upload-bytes", c.max_upload_bytes, "bytes per job upload")
      ->check(CLI::PositiveNumber);
  Add(app, "max-pixels", c.max_pixels, "pixels per image")
      ->check(CLI::PositiveNumber);
  Add(app, "retention-hours", c.retention_hours,
      "finished jobs are deleted after this long (0: keep)")
      ->check(CLI::NonNegativeNumber);
  Add(app, "tls-cert", c.tls_cert, "PEM certificate chain (enables TLS)");
  Add(app, "tls-key", c.tls_key, "PEM private key");
  app.add_flag("--log-json", c.log_json, "log one JSON object per line")
      ->envname("MG_LOG_JSON");
  Add(app, "tenant-max-queued", c.tenant_max_queued,
      "queued+running jobs per tenant (0: no limit)")
      ->check(CLI::NonNegativeNumber);
  Add(app, "tenant-max-bytes", c.tenant_max_bytes,
      "stored bytes per tenant (0: no limit)")
      ->check(CLI::NonNegativeNumber);
  Add(app, "shutdown-grace-seconds", c.shutdown_grace_s,
      "on SIGTERM, wait this long for running jobs before checkpointing")
      ->check(CLI::NonNegativeNumber);
  Add(app, "max-label-bytes", c.max_label_bytes, "bytes of a job label")
      ->check(CLI::Range(0, 1 << 20));
  Add(app, "max-idempotency-key-bytes", c.max_idempotency_key_bytes,
      "bytes of an idempotency key")
      ->check(CLI::Range(0, 1 << 20));
  Add(app, "max-uploads", c.max_uploads, "uploads in progress, all tenants")
      ->check(CLI::Range(1, 100000));
  Add(app, "tenant-max-uploads", c.tenant_max_uploads,
      "uploads in progress per tenant")
      ->check(CLI::Range(1, 100000));
  Add(app, "max-staging-bytes", c.max_staging_bytes,
      "declared bytes of the uploads in progress, all tenants")
      ->check(CLI::PositiveNumber);
  Add(app, "tenant-max-staging-bytes", c.tenant_max_staging_bytes,
      "declared bytes of one tenant's uploads in progress")
      ->check(CLI::PositiveNumber);
  Add(app, "upload-idle-timeout", c.upload_idle_timeout_s,
      "seconds an upload stream may send nothing before it is dropped")
      ->check(CLI::PositiveNumber);
  Add(app, "watch-heartbeat-seconds", c.watch_heartbeat_s,
      "seconds a WatchJob stream may carry no event before a heartbeat")
      ->check(CLI::Range(0.05, 3600.0));
  Add(app, "max-send-message-bytes", c.max_send_message_bytes,
      "bytes of one reply message; ListJobs pages are cut to fit")
      ->check(CLI::Range(kMinSendMessageBytes, kMaxMessageBytes));
  Add(app, "max-concurrent-streams", c.max_concurrent_streams,
      "calls in progress on one client connection")
      ->check(CLI::Range(1, 100000));
  Add(app, "max-connection-idle-seconds", c.max_connection_idle_s,
      "a connection without calls this long is closed")
      ->check(CLI::Range(1.0, kMaxConnectionSeconds));
  Add(app, "max-connection-age-seconds", c.max_connection_age_s,
      "a connection is asked to close after this long (clients reconnect)")
      ->check(CLI::Range(1.0, kMaxConnectionSeconds));
  Add(app, "max-connection-age-grace-seconds", c.max_connection_age_grace_s,
      "calls still open at the age get this long before they are cut")
      ->check(CLI::Range(0.0, kMaxConnectionSeconds));
  Add(app, "grpc-max-threads", c.grpc_max_threads,
      "threads for gRPC calls in progress; beyond, a call is "
      "RESOURCE_EXHAUSTED")
      ->check(CLI::Range(kMinGrpcThreads, 100000));
  Add(app, "tenant-max-watchers", c.tenant_max_watchers,
      "WatchJob streams open at once per tenant")
      ->check(CLI::Range(1, 100000));
  Add(app, "job-max-watchers", c.job_max_watchers,
      "WatchJob streams open at once per job")
      ->check(CLI::Range(1, 100000));
  Add(app, "store", c.store,
      "job store: sqlite (DATA/jobs.db) or postgresql://USER@HOST:PORT/DB "
      "shared by replicas");
  Add(app, "replica", c.replica,
      "this server's name among replicas (default: host name + pid)");
  Add(app, "store-connections", c.store_connections,
      "PostgreSQL connections for the job store's calls (with --store "
      "postgresql://...)")
      ->check(CLI::Range(1, 64));
  Add(app, "lease-seconds", c.lease_seconds,
      "a running job's lease; a replica silent this long loses its jobs")
      ->check(CLI::Range(1.0, 3600.0));
  Add(app, "orphan-sweep-seconds", c.orphan_sweep_s,
      "how often job and attempt folders that no job needs are removed (0: "
      "only at start-up)")
      ->check(CLI::Range(0.0, 86400.0));
  Add(app, "readiness-stall-seconds", c.readiness_stall_seconds,
      "/readyz and the API's health status fail while a running job has "
      "sent no progress for this long (or the job store does not answer)")
      ->check(CLI::Range(1.0, 86400.0));
  Add(app, "max-crashes", c.max_crashes,
      "a job whose runs died with the server this many times in a row "
      "without progress fails at start-up instead of running again")
      ->check(CLI::Range(1, 1000));
  Add(app, "preview-resolution", c.preview_resolution,
      "pixels square of each job's relit preview.png (and turntable)")
      ->check(CLI::Range(16, 2048));
  Add(app, "checkpoint-seconds", c.checkpoint_seconds,
      "seconds of optimisation between a job's progress marks")
      ->check(CLI::PositiveNumber);
  Add(app, "max-job-memory", c.max_job_memory,
      "bytes a job may need at its estimated peak (0: 70% of the least of "
      "the cgroup limit, free address space and RAM, split between workers)")
      ->check(CLI::NonNegativeNumber);
  Add(app, "max-job-device-memory", c.max_job_device_memory,
      "with --device cuda: GPU bytes a job's fit may need at its estimated "
      "peak (0: 70% of the smallest GPU's memory, split between the workers "
      "sharing a GPU)")
      ->check(CLI::NonNegativeNumber);
  Add(app, "limit-iterations", c.limit_iterations,
      "cap on options.iterations, max_iterations, refine_iterations (0: none)")
      ->check(CLI::NonNegativeNumber);
  Add(app, "limit-resolution", c.limit_resolution,
      "cap on working and refine resolutions (0: none)")
      ->check(CLI::NonNegativeNumber);
  Add(app, "limit-time-budget", c.limit_time_budget_s,
      "cap on options.time_budget_s in seconds (0: none)")
      ->check(CLI::NonNegativeNumber);
  Add(app, "default-time-budget", c.default_time_budget_s,
      "wall time in seconds of a job whose options.time_budget_s is 0 "
      "(0: --limit-time-budget)")
      ->check(CLI::NonNegativeNumber);
  app.set_version_flag("--version", c.version);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return CancelledError("help printed");
  } catch (const CLI::CallForVersion&) {
    std::cout << "mgserver " << c.version << "\n";
    return CancelledError("version printed");
  } catch (const CLI::ParseError& e) {
    return InvalidArgumentError(e.what());
  }
  // Refused here, before anything is loaded: a CUDA request on a CPU-only
  // build fails at start-up, not at the first job.
  auto devices = DevicesFor(c.device);
  if (!devices.ok()) return devices.status();
  if (c.max_job_device_memory > 0 && devices->front().is_cpu()) {
    return InvalidArgumentError(
        "--max-job-device-memory prices GPU memory; it needs --device cuda");
  }
  if (c.tenant_max_watchers >= c.grpc_max_threads) {
    return InvalidArgumentError(
        "--tenant-max-watchers " + std::to_string(c.tenant_max_watchers) +
        " must be below --grpc-max-threads " +
        std::to_string(c.grpc_max_threads) +
        ": each watcher holds a thread, and one tenant's must leave some");
  }
  if (c.tenant_max_staging_bytes < c.max_upload_bytes) {
    return InvalidArgumentError(
        "--tenant-max-staging-bytes " +
        std::to_string(c.tenant_max_staging_bytes) +
        " is below --max-upload-bytes " + std::to_string(c.max_upload_bytes) +
        ": no tenant could upload a job of the largest size");
  }
  if (c.tls_cert.empty() != c.tls_key.empty()) {
    return InvalidArgumentError("--tls-cert and --tls-key go together");
  }
  if (c.store != "sqlite" && c.store.rfind("postgresql://", 0) != 0 &&
      c.store.rfind("postgres://", 0) != 0) {
    return InvalidArgumentError("--store " + c.store +
                                ": expected sqlite or a postgresql:// URL");
  }
  if (c.replica.empty()) {
    char host[256] = {};
    gethostname(host, sizeof(host) - 1);
    c.replica = std::string(host) + "-" + std::to_string(getpid());
  }
  if (c.max_job_memory == 0) {
    c.max_job_memory = DefaultJobMemoryBytes(c.workers);
  }
  // The name is a folder (DATA/staging/NAME) and a database key.
  if (c.replica.empty() || c.replica.size() > 128 ||
      c.replica.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMN"
                                  "OPQRSTUVWXYZ0123456789._-") !=
          std::string::npos ||
      c.replica[0] == '.') {
    return InvalidArgumentError(
        "--replica " + c.replica +
        ": use 1-128 letters, digits, '.', '_' or '-', not starting with '.'");
  }
  if (c.threads_per_worker == 0) {
    int hw = static_cast<int>(std::thread::hardware_concurrency());
    c.threads_per_worker = std::max(1, hw / c.workers);
  }
  return c;
}

bool IsLoopbackAddress(const std::string& listen) {
  std::string host = listen.substr(0, listen.rfind(':'));
  return host == "127.0.0.1" || host == "localhost" || host == "[::1]" ||
         host.rfind("127.", 0) == 0;
}

}  // namespace mg::server
