#include "server/config.h"

#include <CLI/CLI.hpp>
#include <thread>

namespace mg::server {

namespace {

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
  app.set_version_flag("--version", c.version);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return CancelledError("help printed");
  } catch (const CLI::CallForVersion&) {
    std::cout << c.version << "\n";
    return CancelledError("version printed");
  } catch (const CLI::ParseError& e) {
    return InvalidArgumentError(e.what());
  }
  if (c.tls_cert.empty() != c.tls_key.empty()) {
    return InvalidArgumentError("--tls-cert and --tls-key go together");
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
