#include "server/jobs/scheduler.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "core/engine/catch_all.h"
#include "server/app/logging.h"
#include "server/jobs/admission.h"
#include "server/jobs/cache_key.h"
#include "server/jobs/heap_release.h"
#include "server/jobs/job_error_code.h"
#include "server/jobs/job_options.h"
#include "server/jobs/job_paths.h"
#include "server/jobs/job_progress.h"
#include "server/jobs/progress_mark.h"
#include "server/jobs/quarantine.h"
#include "server/util/clock.h"
#include "server/store/quota_refusals.h"
#include "server/util/error_reason.h"
#include "server/util/files.h"

namespace mg::server {

namespace fs = std::filesystem;

Scheduler::Scheduler(const ServerConfig& config, JobStore* store, EventHub* hub,
                     ServiceMetrics* metrics, EtaEstimator* eta,
                     const JobRunner* runner, std::string model_fingerprint)
    : config_(config),
      store_(store),
      hub_(hub),
      metrics_(metrics),
      eta_(eta),
      runner_(runner),
      model_fingerprint_(std::move(model_fingerprint)),
      cluster_(store->cluster()) {
  if (cluster_) {
    leases_ = std::make_unique<LeaseKeeper>(
        cluster_, config_.lease_seconds,
        [this](JobRecord* r) { return QuarantineIfCrashed(r); },
        [this](const JobRecord& r) {
          PublishState(r,
                       r.job.state() == pb::QUEUED
                           ? "queued again: its replica stopped renewing "
                             "the lease; the run resumes from its checkpoint"
                           : r.job.error(),
                       0);
        });
  }
}

Scheduler::~Scheduler() {
  Shutdown();
  leases_.reset();  // its thread calls back into members destroyed before it
}

Status Scheduler::Recover() {
  if (cluster_) return RecoverShared();
  RemoveTree(config_.data_dir + "/staging");
  JobQuery pending_query;
  pending_query.states = {pb::QUEUED, pb::RUNNING};
  pending_query.oldest_first = true;
  MG_ASSIGN_OR_RETURN(std::vector<JobRecord> pending,
                      store_->List(pending_query));
  std::lock_guard<std::mutex> lock(mu_);
  for (JobRecord& r : pending) {
    std::string note = "queued (recovered after restart)";
    if (r.job.state() == pb::RUNNING && QuarantineIfCrashed(&r)) {
      MG_RETURN_IF_ERROR(store_->Update(r));
      metrics_->jobs_finished("failed").Increment();
      PublishState(r, r.job.error(), 0);
      LogJob(spdlog::level::warn, r.job.id(), "{}", r.job.error());
      continue;
    }
    if (r.job.state() == pb::RUNNING) {
      r.job.set_state(pb::QUEUED);
      MG_RETURN_IF_ERROR(store_->Update(r));
      note = fs::exists(PathsFor(config_.data_dir, r.job.id()).checkpoint)
                 ? "interrupted run will resume from its checkpoint"
                 : "interrupted run will restart";
      LogJob(spdlog::level::info, r.job.id(), "{}", note);
    }
    queue_.push_back(r.job.id());
    queued_options_[r.job.id()] = {r.job.options(), InputShape(r.job)};
    int position = 0;
    PublishState(r, note, QueuedEtaLocked(r.job.id(), &position));
  }
  // Folders of uploads that never committed.
  std::error_code ec;
  for (const auto& entry :
       fs::directory_iterator(config_.data_dir + "/jobs", ec)) {
    std::string id = entry.path().filename().string();
    if (!store_->Get(id).ok()) {
      spdlog::warn("removing {}: no committed job", entry.path().string());
      RemoveTree(entry.path().string());
    }
  }
  if (!pending.empty()) {
    spdlog::info("recovered {} pending job(s)", pending.size());
  }
  metrics_->queue_depth().Set(static_cast<double>(queue_.size()));
  RefreshGauges();
  return OkStatus();
}

bool Scheduler::QuarantineIfCrashed(JobRecord* record) const {
  return QuarantineIfCrashLoop(
      record, PathsFor(config_.data_dir, record->job.id()).progress,
      config_.max_crashes, NowUnixMs());
}

Status Scheduler::RecoverShared() {
  // Other replicas run, stage and commit in this folder right now: only
  // this replica's staging is certainly stale, and a job folder without a
  // record may be an upload another replica is about to commit.
  RemoveTree(StagingRoot(config_.data_dir, config_.replica));
  const auto orphan_age = std::chrono::hours(1);
  std::error_code ec;
  for (const auto& entry :
       fs::directory_iterator(config_.data_dir + "/jobs", ec)) {
    auto age = fs::file_time_type::clock::now() -
               fs::last_write_time(entry.path(), ec);
    if (ec || age < orphan_age) continue;
    if (store_->Get(entry.path().filename().string()).status().code() ==
        StatusCode::kNotFound) {
      spdlog::warn("removing {}: no committed job for an hour",
                   entry.path().string());
      RemoveTree(entry.path().string());
    }
  }
  // Jobs of replicas that died; live replicas' runs are left alone.
  MG_ASSIGN_OR_RETURN(std::vector<JobRecord> requeued,
                      cluster_->RequeueExpired([this](JobRecord* r) {
                        return QuarantineIfCrashed(r);
                      }));
  for (const JobRecord& r : requeued) {
    PublishState(r,
                 r.job.state() == pb::QUEUED
                     ? "queued again: its replica stopped renewing the lease"
                     : r.job.error(),
                 0);
  }
  RefreshGauges();
  return OkStatus();
}

void Scheduler::Start() {
  metrics_->workers().Set(config_.workers);
  for (int i = 0; i < config_.workers; ++i) {
    workers_.emplace_back(
        [this] { cluster_ ? ClusterWorkerLoop() : WorkerLoop(); });
  }
}

void Scheduler::Shutdown() {
  std::unique_lock<std::mutex> lock(mu_);
  if (stopping_) return;
  accepting_ = false;
  draining_ = true;
  if (!running_.empty()) {
    spdlog::info("shutdown: waiting up to {} s for {} running job(s)",
                 config_.shutdown_grace_s, running_.size());
    drain_cv_.wait_for(lock,
                       std::chrono::duration<double>(config_.shutdown_grace_s),
                       [this] { return running_.empty(); });
  }
  stopping_ = true;
  for (auto& [id, run] : running_) {
    LogJob(spdlog::level::info, id, "interrupted by shutdown; stays queued");
    run->token.Cancel();
  }
  lock.unlock();
  work_cv_.notify_all();
  for (auto& t : workers_) t.join();
  workers_.clear();
}

bool Scheduler::accepting() const {
  std::lock_guard<std::mutex> lock(mu_);
  return accepting_;
}

int64_t Scheduler::CountQueued() const {
  if (cluster_) {  // the queue of every replica
    auto counts = store_->CountByState("");
    return counts.ok() ? (*counts)[pb::QUEUED] : 0;
  }
  return static_cast<int64_t>(queue_.size());
}

Status Scheduler::CheckCapacity(const std::string& tenant,
                                int64_t incoming_bytes) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!accepting_) {
    return Refusal(Reason::kShuttingDown,
                   "server is shutting down; retry against another replica "
                   "or after the restart");
  }
  if (const int64_t queued = CountQueued(); queued >= config_.queue_limit) {
    return QueueFullRefusal(queued, config_.queue_limit);
  }
  if (config_.tenant_max_queued > 0) {
    MG_ASSIGN_OR_RETURN(auto counts, store_->CountByState(tenant));
    int64_t active = counts[pb::QUEUED] + counts[pb::RUNNING];
    if (active >= config_.tenant_max_queued) {
      return TenantQuotaRefusal(active, config_.tenant_max_queued);
    }
  }
  if (config_.tenant_max_bytes > 0) {
    MG_ASSIGN_OR_RETURN(int64_t stored, store_->StoredBytes(tenant));
    if (stored + incoming_bytes > config_.tenant_max_bytes) {
      return TenantStorageRefusal(stored, incoming_bytes,
                                  config_.tenant_max_bytes);
    }
  }
  return OkStatus();
}

StatusOr<bool> Scheduler::Accept(JobRecord* record) {
  const bool queued = record->job.state() == pb::QUEUED;
  const CaptureShape shape = queued ? InputShape(record->job) : CaptureShape{};
  std::unique_lock<std::mutex> lock(mu_);
  // Quotas and the key are decided in the store's transaction: requests
  // racing past CheckCapacity cannot overshoot them.
  StoreQuotas quotas;
  quotas.queue_limit = config_.queue_limit;
  quotas.tenant_max_active = config_.tenant_max_queued;
  quotas.tenant_max_bytes = config_.tenant_max_bytes;
  MG_ASSIGN_OR_RETURN(std::optional<JobRecord> holder,
                      store_->InsertAdmitted(record, quotas));
  if (holder) {
    *record = std::move(*holder);
    return false;
  }
  if (queued && cluster_) {
    PublishState(*record, "accepted",
                 eta_->EstimateJobSeconds(record->job.options(), shape));
  } else if (queued) {
    queue_.push_back(record->job.id());
    queued_options_[record->job.id()] = {record->job.options(), shape};
    metrics_->queue_depth().Set(static_cast<double>(queue_.size()));
    int position = 0;
    PublishState(*record, "accepted",
                 QueuedEtaLocked(record->job.id(), &position));
  } else {
    PublishState(*record, "answered from the result cache", 0);
  }
  lock.unlock();
  work_cv_.notify_one();
  RefreshGauges();
  return true;
}

StatusOr<JobRecord> Scheduler::Cancel(const std::string& id) {
  std::unique_lock<std::mutex> lock(mu_);
  MG_ASSIGN_OR_RETURN(JobRecord r, store_->Get(id));
  if (auto it = running_.find(id); it != running_.end()) {
    it->second->user_cancelled = true;
    it->second->token.Cancel();
    LogJob(spdlog::level::info, id, "cancel requested while running");
    return r;  // the worker records CANCELLED at the next step
  }
  if (cluster_ && r.job.state() == pb::RUNNING) {
    // Running on another replica: its lease keeper sees the request.
    MG_RETURN_IF_ERROR(cluster_->RequestCancel(id));
    LogJob(spdlog::level::info, id, "cancel requested of replica {}",
           r.job.replica());
    return r;
  }
  if (r.job.state() == pb::QUEUED) {
    queue_.erase(std::remove(queue_.begin(), queue_.end(), id), queue_.end());
    queued_options_.erase(id);
    metrics_->queue_depth().Set(static_cast<double>(queue_.size()));
    r.job.set_state(pb::CANCELLED);
    r.job.set_finished_unix_ms(NowUnixMs());
    if (Status s = store_->Update(r); !s.ok()) {
      // A replica claimed it since it was read: cancel the run instead.
      if (!cluster_ || s.code() != StatusCode::kAborted) return s;
      MG_RETURN_IF_ERROR(cluster_->RequestCancel(id));
      return store_->Get(id);
    }
    metrics_->jobs_finished("cancelled").Increment();
    PublishState(r, "cancelled while queued", 0);
    LogJob(spdlog::level::info, id, "cancelled while queued");
    lock.unlock();
    RefreshGauges();
  }
  return r;
}

Status Scheduler::Delete(const std::string& id) {
  std::unique_lock<std::mutex> lock(mu_);
  MG_ASSIGN_OR_RETURN(JobRecord r, store_->Get(id));
  if (auto it = running_.find(id); it != running_.end()) {
    // The worker removes the files once the engine has let go of them.
    it->second->deleted = true;
    it->second->user_cancelled = true;
    it->second->token.Cancel();
  } else {
    queue_.erase(std::remove(queue_.begin(), queue_.end(), id), queue_.end());
    queued_options_.erase(id);
    metrics_->queue_depth().Set(static_cast<double>(queue_.size()));
    // A run on another replica stops at its next renewal: the record and
    // with it the lease are gone.
    RemoveJobFiles(id);
  }
  MG_RETURN_IF_ERROR(store_->Delete(id));
  hub_->Forget(id);
  LogJob(spdlog::level::info, id, "deleted");
  lock.unlock();
  RefreshGauges();
  return OkStatus();
}

Status Scheduler::AdmitCost(const pb::JobOptions& options,
                            const CaptureShape& shape) const {
  return Admit(options, shape, runner_->model(), AdmissionLimitsFor(config_));
}

void Scheduler::Decorate(pb::Job* job) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (auto it = running_.find(job->id()); it != running_.end()) {
      // Taken by a worker that has not published its first estimate yet.
      const double live = it->second->live.eta_seconds();
      job->set_eta_seconds(live >= 0 ? live
                                     : eta_->EstimateJobSeconds(
                                           job->options(), it->second->shape));
      *job->mutable_progress() = it->second->live.progress();
      return;
    }
    if (job->state() != pb::QUEUED) return;
    int position = 0;
    const double eta = QueuedEtaLocked(job->id(), &position);
    job->set_queue_position(position);
    if (eta >= 0) {
      job->set_eta_seconds(eta);
      return;
    }
  }
  // Not in this server's queue (a replica's, or a worker has just taken
  // it): its own run alone, the headers read without the lock.
  job->set_eta_seconds(
      eta_->EstimateJobSeconds(job->options(), InputShape(*job)));
}

double Scheduler::QueuedEtaLocked(const std::string& id, int* position) const {
  // Jobs ahead share the workers; this job's own run comes after them.
  double ahead = 0;
  *position = 0;
  for (const std::string& q : queue_) {
    auto opts = queued_options_.find(q);
    double est = opts == queued_options_.end()
                     ? 0
                     : eta_->EstimateJobSeconds(opts->second.options,
                                                opts->second.shape);
    if (q == id) return ahead / std::max(1, config_.workers) + est;
    ahead += est;
    ++*position;
  }
  return -1;
}

CaptureShape Scheduler::InputShape(const pb::Job& job) const {
  return CaptureShapeOf(job, PathsFor(config_.data_dir, job.id()).input);
}

void Scheduler::PublishState(const JobRecord& r, const std::string& message,
                             double eta_seconds) {
  pb::JobEvent e;
  e.set_kind(pb::STATE);
  e.set_state(r.job.state());
  e.set_message(message.empty() ? r.job.error() : message);
  e.set_eta_seconds(eta_seconds);
  if (r.job.state() == pb::SUCCEEDED) {
    pb::JobEvent summary;
    summary.set_kind(pb::SUMMARY);
    summary.set_state(pb::SUCCEEDED);
    summary.set_summary_json(r.job.summary_json());
    hub_->Publish(r.job.id(), std::move(summary));
  }
  hub_->Publish(r.job.id(), std::move(e));
}

void Scheduler::RefreshGauges() {
  // Shared store: only the metrics leader exports the cluster's job counts
  // and queue (which autoscaling reads, deploy/kubernetes/scale-out/); the
  // others export zeros, so that a sum over replicas counts each job once.
  bool leader = true;
  if (cluster_) {
    StatusOr<bool> held = cluster_->HoldMetricsLeadership();
    leader = held.ok() && *held;
  }
  metrics_->metrics_leader().Set(leader ? 1 : 0);
  last_gauge_refresh_ = std::chrono::steady_clock::now();
  auto counts = store_->CountByState("");
  if (!counts.ok()) return;
  const double share = leader ? 1 : 0;
  if (cluster_) {
    metrics_->queue_depth().Set(share *
                                static_cast<double>((*counts)[pb::QUEUED]));
  }
  for (auto& [state, n] : *counts) {
    std::string name = StateName(state);
    for (char& c : name) c = static_cast<char>(tolower(c));
    metrics_->jobs(name).Set(share * static_cast<double>(n));
  }
}

void Scheduler::RemoveJobFiles(const std::string& id) {
  RemoveTree(PathsFor(config_.data_dir, id).dir);
}

void Scheduler::WorkerLoop() {
  while (true) {
    std::string id;
    auto run = std::make_shared<RunningJob>();
    {
      std::unique_lock<std::mutex> lock(mu_);
      work_cv_.wait(lock, [this] {
        return stopping_ || (!draining_ && !queue_.empty());
      });
      if (stopping_ || draining_) return;
      id = queue_.front();
      queue_.pop_front();
      if (auto q = queued_options_.find(id); q != queued_options_.end()) {
        run->shape = q->second.shape;
        queued_options_.erase(q);
      }
      running_[id] = run;
      metrics_->queue_depth().Set(static_cast<double>(queue_.size()));
    }
    metrics_->WorkerStarted();
    // The worker thread's wall: the runner returns Status, but the
    // bookkeeping around it must not end the process either.
    const auto execute = [&] {
      Execute(id, run);
      return OkStatus();
    };
    if (Status s = CatchAll("worker", execute); !s.ok()) {
      LogJob(spdlog::level::err, id, "{}", s.ToString());
    }
    ReleaseFreeHeap();  // the job's memory is freed by now
    metrics_->WorkerFinished();
    {
      std::lock_guard<std::mutex> lock(mu_);
      running_.erase(id);
    }
    drain_cv_.notify_all();
    RefreshGauges();
  }
}

void Scheduler::Execute(const std::string& id,
                        const std::shared_ptr<RunningJob>& run) {
  auto got = store_->Get(id);
  if (!got.ok()) {
    LogJob(spdlog::level::err, id, "cannot load record: {}",
           got.status().ToString());
    return;
  }
  JobRecord r = std::move(got).value();
  if (r.job.state() != pb::QUEUED) return;
  if (run->token.cancelled()) {  // cancelled between dequeue and start
    std::lock_guard<std::mutex> lock(mu_);
    if (run->deleted) return;
    r.job.set_state(pb::CANCELLED);
    r.job.set_finished_unix_ms(NowUnixMs());
    if (Status s = store_->Update(r); !s.ok()) {
      LogJob(spdlog::level::err, id, "cannot record cancel: {}", s.ToString());
    }
    metrics_->jobs_finished("cancelled").Increment();
    PublishState(r, "cancelled", 0);
    return;
  }
  // Limits may have changed since the job was accepted (a restart with
  // other flags): what cannot fit now is not started.
  if (Status fits = AdmitCost(
          r.job.options(),
          CaptureShapeOf(r.job, PathsFor(config_.data_dir, id).input));
      !fits.ok()) {
    std::lock_guard<std::mutex> lock(mu_);
    r.job.set_state(pb::FAILED);
    r.job.set_error(std::string(StatusCodeName(fits.code())) + ": " +
                    HumanMessage(fits));
    r.job.set_error_code(pb::JOB_ERROR_RESOURCE_EXHAUSTED);
    r.job.set_finished_unix_ms(NowUnixMs());
    if (Status s = store_->Update(r); !s.ok()) {
      LogJob(spdlog::level::err, id, "cannot record outcome: {}", s.ToString());
    }
    metrics_->jobs_finished("failed").Increment();
    PublishState(r, r.job.error(), 0);
    return;
  }
  if (Status s = BeginRun(PathsFor(config_.data_dir, id).progress); !s.ok()) {
    LogJob(spdlog::level::warn, id, "{}", s.ToString());
  }
  r.job.set_state(pb::RUNNING);
  r.job.set_started_unix_ms(NowUnixMs());
  r.job.set_attempts(r.job.attempts() + 1);
  if (Status s = store_->Update(r); !s.ok()) {
    LogJob(spdlog::level::err, id, "cannot mark running: {}", s.ToString());
    return;
  }
  Run(std::move(r), run);
}

void Scheduler::ClusterWorkerLoop() {
  // Between claims a worker sleeps until the store announces a change
  // (LISTEN/NOTIFY), polling as the fallback.
  constexpr auto kClaimPoll = std::chrono::milliseconds(500);
  int64_t generation =
      cluster_->WaitForChange(-1, std::chrono::milliseconds(0));
  bool claim_failing = false;
  while (true) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (stopping_ || draining_) return;
    }
    StatusOr<std::optional<JobRecord>> claimed =
        cluster_->Claim(leases_->lease_ms());
    if (!claimed.ok() && !claim_failing) {
      spdlog::warn("cannot claim jobs: {}", claimed.status().message());
    }
    claim_failing = !claimed.ok();
    if (!claimed.ok() || !*claimed) {
      const int64_t seen = generation;
      generation = cluster_->WaitForChange(generation, kClaimPoll);
      // Jobs came or went; or, now and then, a leader may have gone.
      if (generation != seen || std::chrono::steady_clock::now() -
                                        last_gauge_refresh_.load() >=
                                    kGaugeRefresh) {
        RefreshGauges();
      }
      continue;
    }
    JobRecord r = std::move(**claimed);
    const std::string id = r.job.id();
    // Only after the claim commits RUNNING (the claim picks the job): a
    // death in between finds the previous run's mark and counts no crash.
    if (Status s = BeginRun(PathsFor(config_.data_dir, id).progress); !s.ok()) {
      LogJob(spdlog::level::warn, id, "{}", s.ToString());
    }
    auto run = std::make_shared<RunningJob>();
    run->shape = InputShape(r.job);
    {
      std::lock_guard<std::mutex> lock(mu_);
      running_[id] = run;
      if (stopping_) run->token.Cancel();  // claimed as shutdown began
    }
    leases_->Track(
        id, [this, id](LeaseKeeper::Verdict v) { OnLeaseVerdict(id, v); });
    metrics_->WorkerStarted();
    Run(std::move(r), run);
    ReleaseFreeHeap();  // the job's memory is freed by now
    metrics_->WorkerFinished();
    leases_->Untrack(id);
    {
      std::lock_guard<std::mutex> lock(mu_);
      running_.erase(id);
    }
    drain_cv_.notify_all();
    RefreshGauges();
  }
}

void Scheduler::OnLeaseVerdict(const std::string& id,
                               LeaseKeeper::Verdict verdict) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = running_.find(id);
  if (it == running_.end()) return;
  if (verdict == LeaseKeeper::Verdict::kLost) {
    if (!it->second->lease_lost) {
      LogJob(spdlog::level::warn, id,
             "lease lost: stopping the run; another replica resumes it");
    }
    it->second->lease_lost = true;
  } else if (!it->second->user_cancelled) {
    LogJob(spdlog::level::info, id, "cancel requested through a replica");
    it->second->user_cancelled = true;
  }
  it->second->token.Cancel();
}

void Scheduler::Run(JobRecord r, const std::shared_ptr<RunningJob>& run) {
  const std::string id = r.job.id();
  const std::string method =
      MethodName(NormalizeJobOptions(r.job.options()).method());
  if (r.job.attempts() == 1) {
    metrics_->queue_wait(method).Observe(
        static_cast<double>(r.job.started_unix_ms() - r.job.created_unix_ms()) /
        1000);
  }
  RefreshGauges();
  double estimate = eta_->EstimateJobSeconds(r.job.options(), run->shape);
  run->live.set_eta_seconds(estimate);
  PublishState(r, "running (attempt " + std::to_string(r.job.attempts()) + ")",
               estimate);
  LogFields fields;
  fields.job_id = id;
  fields.tenant = r.tenant;
  fields.method = method;
  ScopedLogFields log_scope(fields);  // also the engine's lines of this run
  spdlog::info("running (attempt {})", r.job.attempts());

  JobProgress progress(id, r.job.options(), hub_, metrics_, eta_, &run->live);
  auto t0 = std::chrono::steady_clock::now();
  StatusOr<JobRunResult> result = runner_->Run(r, &progress, &run->token);
  const std::string failed_stage = progress.stage();
  progress.Finish(result.ok() && !run->token.cancelled());
  double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();

  std::unique_lock<std::mutex> lock(mu_);
  if (run->deleted) {
    RemoveJobFiles(id);
    return;
  }
  if (run->lease_lost) return;  // the lease's holder commits, not this run
  if (run->token.cancelled() && !run->user_cancelled) {
    // Shutdown: the record goes back to QUEUED; the checkpoint resumes it.
    r.job.set_state(pb::QUEUED);
    if (Status s = store_->Update(r); !s.ok()) {
      LogJob(spdlog::level::err, id, "cannot requeue: {}", s.ToString());
    }
    return;
  }
  r.job.set_finished_unix_ms(NowUnixMs());
  std::string outcome;
  if (result.ok()) {
    r.job.set_state(pb::SUCCEEDED);
    r.job.set_summary_json(result->summary_json);
    r.cache_key = RekeyForModel(r.cache_key, model_fingerprint_);
    metrics_->nonfinite_events().Increment(result->nonfinite_events);
    outcome = "succeeded";
  } else if (run->user_cancelled) {
    r.job.set_state(pb::CANCELLED);
    outcome = "cancelled";
  } else {
    r.job.set_state(pb::FAILED);
    r.job.set_error(result.status().ToString());
    r.job.set_error_code(
        JobErrorCodeFor(result.status(), failed_stage,
                        NeedsModel(NormalizeJobOptions(r.job.options())) &&
                            model_fingerprint_.empty()));
    outcome = "failed";
  }
  r.stored_bytes = TreeBytes(PathsFor(config_.data_dir, id).dir);
  if (Status s = store_->Update(r); !s.ok()) {
    LogJob(spdlog::level::err, id, "cannot record outcome: {}", s.ToString());
    // Shared store: the lease went to another replica meanwhile.
    if (cluster_) return;
  }
  metrics_->jobs_finished(outcome).Increment();
  metrics_->job_duration().Observe(seconds);
  metrics_->job_run(method).Observe(seconds);
  PublishState(r, outcome == "failed" ? r.job.error() : outcome, 0);
  if (outcome == "failed") {
    LogJob(spdlog::level::warn, id, "failed after {:.1f} s: {}", seconds,
           r.job.error());
  } else {
    LogJob(spdlog::level::info, id, "{} after {:.1f} s", outcome, seconds);
  }
}

}  // namespace mg::server
