#include "server/app/server_app.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <signal.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "core/engine/device.h"
#include "core/engine/model.h"
#include "core/engine/threads.h"
#include "server/api/auth.h"
#include "server/api/server_info.h"
#include "server/api/service_impl.h"
#include "server/app/connection_limits.h"
#include "server/app/data_dir_lock.h"
#include "server/app/http_endpoints.h"
#include "server/util/periodic_task.h"
#include "server/app/readiness.h"
#include "server/events/event_archive.h"
#include "server/events/event_hub.h"
#include "server/events/event_log.h"
#include "server/jobs/eta.h"
#include "server/jobs/eta_calibration.h"
#include "server/jobs/job_runner.h"
#include "server/jobs/orphan_sweep.h"
#include "server/jobs/scheduler.h"
#include "server/metrics/service_metrics.h"
#include "server/store/open_job_store.h"
#include "server/upload/upload_receiver.h"
#include "server/util/clock.h"
#include "server/util/files.h"
#include "server/util/logging.h"

namespace mg::server {

namespace {

constexpr int kMaxMessageBytes = 8 << 20;  // chunks are 1 MiB

// Above the largest header the server accepts, so that an over-long field
// is refused by the service, naming it, and not by gRPC.
int MaxReceiveMessageBytes(const ServerConfig& c) {
  constexpr int64_t kPerFile = kMaxFileNameBytes + 32;  // name, size, tags
  constexpr int64_t kOptions = 64 << 10;
  const int64_t header = (int64_t{c.max_images} + 4) * kPerFile +
                         c.max_label_bytes + c.max_idempotency_key_bytes +
                         kOptions;
  return static_cast<int>(std::min<int64_t>(
      std::max<int64_t>(kMaxMessageBytes, 2 * header), INT32_MAX));
}
constexpr char kServiceName[] = "materialgan.v1.MaterialGan";
// How often readiness probes the store and the workers.
constexpr double kReadinessPeriodSeconds = 1;
// Pings on idle connections keep a quiet WatchJob stream alive through load
// balancers and NATs that drop connections idle for minutes; clients may
// ping as often as every kMinClientPingMs (mgclient: client/connection.cc).
constexpr int kKeepaliveTimeMs = 60'000;
constexpr int kKeepaliveTimeoutMs = 20'000;
constexpr int kMinClientPingMs = 10'000;

StatusOr<std::string> ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return InvalidArgumentError("cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

StatusOr<std::shared_ptr<grpc::ServerCredentials>> Credentials(
    const ServerConfig& c) {
  if (c.tls_cert.empty()) return grpc::InsecureServerCredentials();
  grpc::SslServerCredentialsOptions ssl;
  grpc::SslServerCredentialsOptions::PemKeyCertPair pair;
  MG_ASSIGN_OR_RETURN(pair.cert_chain, ReadFile(c.tls_cert));
  MG_ASSIGN_OR_RETURN(pair.private_key, ReadFile(c.tls_key));
  ssl.pem_key_cert_pairs.push_back(std::move(pair));
  return grpc::SslServerCredentials(ssl);
}

// Deletes finished jobs past the retention period.
void DeleteExpired(double hours, JobStore* store, Scheduler* scheduler) {
  JobQuery q;
  q.states = {pb::SUCCEEDED, pb::FAILED, pb::CANCELLED};
  q.finished_before_ms = NowUnixMs() - static_cast<int64_t>(hours * 3.6e6);
  if (auto expired = store->List(q); expired.ok()) {
    for (const JobRecord& r : *expired) {
      LogJob(spdlog::level::info, r.job.id(), "past retention, deleting");
      scheduler->Delete(r.job.id());
    }
  }
}

// Removes what no job needs under DATA/jobs (server/jobs/orphan_sweep.h).
void SweepJobFolders(JobStore* store, const std::string& data_dir) {
  const SweepCounts swept = SweepOrphans(
      store, data_dir,
      std::chrono::duration_cast<std::chrono::seconds>(kUploadCommitWindow));
  if (swept.job_folders + swept.attempt_folders > 0) {
    spdlog::info(
        "sweep: removed {} job folder(s) of no job and {} attempt "
        "folder(s)",
        swept.job_folders, swept.attempt_folders);
  }
}

// Every file of the model, not only the generator: latent files and VGG
// weights change materialgan results too.
std::string ModelFingerprint(const Model& model) {
  std::string fingerprint;
  for (const ManifestEntry& e : model.manifest) {
    fingerprint += e.role + " " + e.sha256 + "\n";
  }
  return fingerprint;
}

}  // namespace

void BlockShutdownSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

int RunServer(const ServerConfig& config) {
  SetupLogging(config.log_json);
  if (Status s = MakeDirs(config.data_dir); !s.ok()) {
    spdlog::critical("{}", s.message());
    return 1;
  }
  // Before anything reads or changes the folder: a second server on it
  // would requeue this one's running jobs and wipe its uploads. Replicas
  // of a shared store coordinate through the store instead.
  std::optional<DataDirLock> data_lock;
  if (!config.shared_store()) {
    auto locked = DataDirLock::Acquire(config.data_dir);
    if (!locked.ok()) {
      spdlog::critical("{}", locked.status().message());
      return 1;
    }
    data_lock.emplace(std::move(locked).value());
  }
  for (const std::string& dir :
       {config.data_dir + "/jobs", config.data_dir + "/cache"}) {
    if (Status s = MakeDirs(dir); !s.ok()) {
      spdlog::critical("{}", s.message());
      return 1;
    }
  }

  TokenAuth auth;
  if (!config.tokens_file.empty()) {
    auto loaded = TokenAuth::FromFile(config.tokens_file);
    if (!loaded.ok()) {
      spdlog::critical("{}", loaded.status().message());
      return 1;
    }
    auth = std::move(loaded).value();
    spdlog::info("authentication on: {} token(s) from {}", auth.num_tokens(),
                 config.tokens_file);
    if (config.tls_cert.empty() && !IsLoopbackAddress(config.listen)) {
      spdlog::warn(
          "tokens without TLS on {}: bearer tokens cross the network in "
          "clear text (give --tls-cert and --tls-key)",
          config.listen);
    }
  } else if (!IsLoopbackAddress(config.listen)) {
    spdlog::warn(
        "no --tokens file: anyone who can reach {} can submit and read jobs "
        "(authentication is off)",
        config.listen);
  }

  std::unique_ptr<Model> model;
  // An empty model directory (the image's /models volume before weights are
  // added) means "per-pixel only", not a start-up failure.
  std::error_code model_ec;
  if (!config.model.empty() &&
      std::filesystem::is_directory(config.model, model_ec) &&
      std::filesystem::is_empty(config.model, model_ec)) {
    spdlog::warn(
        "model directory {} is empty: only method perpixel is "
        "available until materialgan.pth is added",
        config.model);
  } else if (!config.model.empty()) {
    auto loaded = LoadModel(config.model);
    if (!loaded.ok()) {
      spdlog::critical("cannot load model {}: {}", config.model,
                       loaded.status().ToString());
      return 1;
    }
    model = std::make_unique<Model>(std::move(loaded).value());
    spdlog::info("model {} (generator sha256 {})", config.model,
                 model->generator_sha256);
  } else {
    spdlog::info("no --model: only method perpixel is available");
  }
  SetEngineThreads(config.threads_per_worker);

  auto opened = OpenJobStore(config);
  if (!opened.ok()) {
    spdlog::critical("{}", opened.status().message());
    return 1;
  }
  std::unique_ptr<JobStore> store = std::move(opened).value();
  const std::string fingerprint = model ? ModelFingerprint(*model) : "";
  ServiceMetrics metrics(config.version,
                         model ? ModelHash(fingerprint) : "none");
  // Finished jobs' events live on disk, not in memory (event_archive.h).
  EventArchive archive(config.data_dir);
  EventHub hub;
  hub.SetArchive(&archive);
  // Replicas serve each other's watchers from the store's event log.
  std::unique_ptr<EventLog> event_log;
  if (config.shared_store()) {
    event_log = std::make_unique<EventLog>(store.get());
    hub.SetSink(
        [log = event_log.get()](const std::string& id, const pb::JobEvent& e) {
          log->Append(id, e);
        });
  }
  EtaEstimator eta(model.get());
  // This machine's step times before the first job's ETA
  // (server/jobs/eta_calibration.h).
  if (auto timed = CalibrateStepTimes(model.get(), &eta); timed.ok()) {
    spdlog::info(
        "ETA calibration: a per-pixel step takes {:.3f} s at 256^2{} (timed "
        "in {:.1f} s)",
        timed->perpixel_step_s,
        model ? fmt::format(", a materialgan step {:.3f} s",
                            timed->materialgan_step_s)
              : "",
        timed->seconds);
  } else {
    spdlog::warn("ETA calibration failed, first estimates use priors: {}",
                 timed.status().ToString());
  }
  // ParseServerConfig has checked the device.
  const std::vector<torch::Device> devices = DevicesFor(config.device).value();
  JobRunner runner(config.data_dir, model.get(), config.checkpoint_seconds,
                   config.preview_resolution, devices);
  Scheduler scheduler(config, store.get(), &hub, &metrics, &eta, &runner,
                      fingerprint);
  if (Status s = scheduler.Recover(); !s.ok()) {
    spdlog::critical("recovering jobs: {}", s.ToString());
    return 1;
  }

  std::vector<pb::ModelFile> model_files;
  if (model) {
    for (const ManifestEntry& e : model->manifest) {
      pb::ModelFile* file = &model_files.emplace_back();
      file->set_name(std::filesystem::path(e.path).filename().string());
      file->set_size(e.bytes);
      file->set_sha256(e.sha256);
    }
  }
  ServiceDeps deps{&config,    store.get(), &hub,        &metrics,
                   &scheduler, &auth,       fingerprint, model_files};
  MaterialGanService service(deps);
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  auto creds = Credentials(config);
  if (!creds.ok()) {
    spdlog::critical("TLS: {}", creds.status().message());
    return 1;
  }
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(config.listen, *creds, &port);
  // gRPC sets SO_REUSEPORT by default: a second mgserver on a taken port
  // would then start and silently take a share of its connections (with
  // other data and settings). Refusing the port makes it fail instead.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.SetMaxReceiveMessageSize(MaxReceiveMessageBytes(config));
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, kKeepaliveTimeMs);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS,
                             kKeepaliveTimeoutMs);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  builder.AddChannelArgument(
      GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, kMinClientPingMs);
  ApplyConnectionLimits(config, &builder);
  builder.RegisterService(&service);
  std::vector<
      std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>>
      interceptors;
  interceptors.push_back(metrics.grpc_server().InterceptorFactory());
  builder.experimental().SetInterceptorCreators(std::move(interceptors));
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) {
    spdlog::critical("cannot listen on {}", config.listen);
    return 1;
  }
  grpc::HealthCheckServiceInterface* health = server->GetHealthCheckService();
  health->SetServingStatus(kServiceName, true);
  health->SetServingStatus(true);  // service "": liveness, up while serving

  // The API service's health status and /readyz follow readiness.
  std::atomic<bool> serving{false};
  Readiness readiness(
      {[&store] { return store->Ping(); },
       [&scheduler] { return scheduler.SecondsSinceProgress(); }},
      config.readiness_stall_seconds, kReadinessPeriodSeconds,
      [health](const std::string& reason) {
        if (reason.empty()) {
          spdlog::info("ready again");
        } else {
          spdlog::warn("not ready: {}", reason);
        }
        health->SetServingStatus(kServiceName, reason.empty());
      });
  std::unique_ptr<HttpEndpoints> http;
  if (config.metrics_listen != "off") {
    http = std::make_unique<HttpEndpoints>(
        [&metrics] { return metrics.Exposition(); },
        [&serving, &readiness]() -> std::string {
          return serving ? readiness.reason() : "not serving yet, or stopping";
        });
    if (Status s = http->Start(config.metrics_listen); !s.ok()) {
      spdlog::critical("{}", s.message());
      return 1;
    }
  }
  scheduler.Start();
  std::optional<PeriodicTask> retention, orphan_sweep;
  if (config.retention_hours > 0) {
    retention.emplace(std::chrono::minutes(1), [&] {
      DeleteExpired(config.retention_hours, store.get(), &scheduler);
    });
  }
  if (config.orphan_sweep_s > 0) {
    orphan_sweep.emplace(
        std::chrono::milliseconds(
            static_cast<int64_t>(config.orphan_sweep_s * 1000)),
        [&] { SweepJobFolders(store.get(), config.data_dir); });
  }
  serving = true;
  spdlog::info(
      "mgserver {} listening on {} (port {}), metrics on {}, data {}, {} "
      "worker(s) x {} thread(s) on {} ({} device(s))",
      config.version, config.listen, port, config.metrics_listen,
      config.data_dir, config.workers, config.threads_per_worker, config.device,
      devices.size());

  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  int sig = 0;
  sigwait(&set, &sig);
  spdlog::info("signal {}: shutting down", sig);

  serving = false;
  readiness.Stop();
  health->SetServingStatus(kServiceName, false);
  health->SetServingStatus(false);
  scheduler.Shutdown();
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  if (http) http->Stop();
  (void)store->RetireReplica();  // the name is free at once
  spdlog::info("stopped");
  return 0;
}

}  // namespace mg::server
