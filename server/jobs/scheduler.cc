#include "server/jobs/scheduler.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <optional>

#include "core/engine/catch_all.h"
#include "server/jobs/admission.h"
#include "server/jobs/attempt_files.h"
#include "server/jobs/cache_key.h"
#include "server/jobs/heap_release.h"
#include "server/jobs/job_error_code.h"
#include "server/jobs/job_options.h"
#include "server/jobs/job_progress.h"
#include "server/jobs/orphan_sweep.h"
#include "server/jobs/quarantine.h"
#include "server/store/quotas.h"
#include "server/util/clock.h"
#include "server/util/error_reason.h"
#include "server/util/files.h"
#include "server/util/job_paths.h"
#include "server/util/logging.h"

namespace mg::server {

namespace fs = std::filesystem;

namespace {

StoreQuotas QuotasOf(const ServerConfig& config) {
  StoreQuotas quotas;
  quotas.queue_limit = config.queue_limit;
  quotas.tenant_max_active = config.tenant_max_queued;
  quotas.tenant_max_bytes = config.tenant_max_bytes;
  return quotas;
}

}  // namespace

Scheduler::Scheduler(const ServerConfig& config, JobStore* store, EventHub* hub,
                     ServiceMetrics* metrics, EtaEstimator* eta,
                     const JobRunner* runner, std::string model_fingerprint)
    : config_(config),
      store_(store),
      hub_(hub),
      metrics_(metrics),
      eta_(eta),
      runner_(runner),
      model_fingerprint_(std::move(model_fingerprint)) {
  leases_ = std::make_unique<LeaseKeeper>(
      store_, config_.lease_seconds,
      [this](JobRecord* r) { return QuarantineIfCrashed(r); },
      [this](const JobRecord& r) {
        Announce(r,
                 r.job.state() == pb::QUEUED
                     ? "queued again: its server stopped renewing the "
                       "lease; the run resumes from its checkpoint"
                     : r.job.error(),
                 0);
      });
}

Scheduler::~Scheduler() {
  Shutdown();
  leases_.reset();  // its thread calls back into members destroyed before it
}

Status Scheduler::Recover() {
  // Only this server's staging is certainly stale; on a shared store a job
  // folder without a record may be an upload another replica is about to
  // commit, so only old ones are orphans there.
  const bool shared = config_.shared_store();
  RemoveTree(StagingRoot(config_.data_dir, shared ? config_.replica : ""));
  const SweepCounts swept =
      SweepOrphans(store_, config_.data_dir,
                   shared ? std::chrono::duration_cast<std::chrono::seconds>(
                                kUploadCommitWindow)
                          : std::chrono::seconds(0));
  if (swept.job_folders + swept.attempt_folders > 0) {
    spdlog::info("removed {} job folder(s) of no job and {} attempt folder(s)",
                 swept.job_folders, swept.attempt_folders);
  }
  // Runs of dead servers (this one's previous process included: the store's
  // RegisterReplica ended its leases); live replicas' runs are left alone.
  MG_ASSIGN_OR_RETURN(std::vector<JobRecord> requeued,
                      store_->RequeueExpired([this](JobRecord* r) {
                        return QuarantineIfCrashed(r);
                      }));
  for (const JobRecord& r : requeued) {
    const std::optional<int> from =
        NewestStartedAttempt(config_.data_dir, r.job.id(), r.job.attempts());
    Announce(r,
             r.job.state() != pb::QUEUED ? r.job.error()
             : from && fs::exists(
                           AttemptPathsFor(config_.data_dir, r.job.id(), *from)
                               .checkpoint)
                 ? "interrupted run will resume from its checkpoint"
                 : "interrupted run will restart",
             0);
  }
  JobQuery queued_query;
  queued_query.states = {pb::QUEUED};
  queued_query.oldest_first = true;
  MG_ASSIGN_OR_RETURN(std::vector<JobRecord> queued,
                      store_->List(queued_query));
  std::lock_guard<std::mutex> lock(mu_);
  for (const JobRecord& r : queued) {
    queue_.push_back(r.job.id());
    queued_options_[r.job.id()] = {r.job.options(), InputShape(r.job)};
    // The embedded store's watchers are served from the hub, which starts
    // empty: give them the job's state (a shared store's log has it).
    if (!shared) {
      int position = 0;
      PublishState(r, "queued (recovered after restart)",
                   QueuedEtaLocked(r.job.id(), &position));
    }
  }
  if (!requeued.empty() || !queued.empty()) {
    spdlog::info("recovered {} interrupted and {} queued job(s)",
                 requeued.size(), queued.size());
  }
  return OkStatus();
}

bool Scheduler::QuarantineIfCrashed(JobRecord* record) const {
  // The dead attempt's mark; one that died before writing it left the
  // mark of the attempt before, so its death counts as that run's end.
  const std::string& id = record->job.id();
  const int attempt =
      NewestStartedAttempt(config_.data_dir, id, record->job.attempts())
          .value_or(record->job.attempts());
  return QuarantineIfCrashLoop(
      record, AttemptPathsFor(config_.data_dir, id, attempt).progress,
      config_.max_crashes, NowUnixMs());
}

void Scheduler::Start() {
  metrics_->workers().Set(config_.workers);
  for (int i = 0; i < config_.workers; ++i) {
    workers_.emplace_back([this] { WorkerLoop(); });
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
  for (auto& [key, run] : running_) {
    LogJob(spdlog::level::info, key.first,
           "interrupted by shutdown; stays queued");
    run->token.Cancel();
  }
  lock.unlock();
  for (auto& t : workers_) t.join();
  workers_.clear();
}

bool Scheduler::accepting() const {
  std::lock_guard<std::mutex> lock(mu_);
  return accepting_;
}

Status Scheduler::CheckCapacity(const std::string& tenant,
                                int64_t incoming_bytes) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!accepting_) {
    return Refusal(Reason::kShuttingDown,
                   "server is shutting down; retry against another replica "
                   "or after the restart");
  }
  QuotaUsage usage;
  MG_ASSIGN_OR_RETURN(auto all, store_->CountByState(""));
  usage.queued = all[pb::QUEUED];
  if (config_.tenant_max_queued > 0) {
    MG_ASSIGN_OR_RETURN(auto mine, store_->CountByState(tenant));
    usage.tenant_active = mine[pb::QUEUED] + mine[pb::RUNNING];
  }
  if (config_.tenant_max_bytes > 0) {
    MG_ASSIGN_OR_RETURN(usage.tenant_bytes, store_->StoredBytes(tenant));
  }
  return CheckQuotas(QuotasOf(config_), usage, /*queued=*/true, incoming_bytes);
}

StatusOr<bool> Scheduler::Accept(JobRecord* record) {
  const bool queued = record->job.state() == pb::QUEUED;
  const CaptureShape shape = queued ? InputShape(record->job) : CaptureShape{};
  std::unique_lock<std::mutex> lock(mu_);
  // Quotas and the key are decided in the store's transaction: requests
  // racing past CheckCapacity cannot overshoot them.
  MG_ASSIGN_OR_RETURN(std::optional<JobRecord> holder,
                      store_->InsertAdmitted(record, QuotasOf(config_)));
  if (holder) {
    *record = std::move(*holder);
    return false;
  }
  if (queued) {
    queue_.push_back(record->job.id());
    queued_options_[record->job.id()] = {record->job.options(), shape};
    int position = 0;
    PublishState(*record, "accepted",
                 QueuedEtaLocked(record->job.id(), &position));
  } else {
    PublishState(*record, "answered from the result cache", 0);
  }
  lock.unlock();
  RefreshGauges();
  return true;
}

StatusOr<JobRecord> Scheduler::Cancel(const std::string& id) {
  std::unique_lock<std::mutex> lock(mu_);
  MG_ASSIGN_OR_RETURN(JobRecord r, store_->Get(id));
  if (const auto runs = RunsOfLocked(id); !runs.empty()) {
    for (const auto& run : runs) {
      run->user_cancelled = true;
      run->token.Cancel();
    }
    LogJob(spdlog::level::info, id, "cancel requested while running");
    return r;  // the worker records CANCELLED at the next step
  }
  if (r.job.state() == pb::RUNNING) {
    // Running on another replica: its lease keeper sees the request.
    MG_RETURN_IF_ERROR(store_->RequestCancel(id));
    LogJob(spdlog::level::info, id, "cancel requested of replica {}",
           r.job.replica());
    return r;
  }
  if (r.job.state() == pb::QUEUED) {
    ForgetQueuedLocked(id);
    if (Status s = Transition(&r, pb::CANCELLED, "cancelled while queued");
        !s.ok()) {
      // A worker claimed it since it was read: cancel the run instead.
      if (s.code() != StatusCode::kAborted) return s;
      MG_RETURN_IF_ERROR(store_->RequestCancel(id));
      return store_->Get(id);
    }
    lock.unlock();
    RefreshGauges();
  }
  return r;
}

Status Scheduler::Delete(const std::string& id) {
  std::unique_lock<std::mutex> lock(mu_);
  MG_RETURN_IF_ERROR(store_->Get(id).status());
  // The record first: a run anywhere can no longer commit, and ends by
  // removing what it wrote (EndStaleAttempt) if it outlives the files.
  MG_RETURN_IF_ERROR(store_->Delete(id));
  if (const auto runs = RunsOfLocked(id); !runs.empty()) {
    // The worker removes the files once the engine has let go of them.
    for (const auto& run : runs) {
      run->deleted = true;
      run->user_cancelled = true;
      run->token.Cancel();
    }
  } else {
    ForgetQueuedLocked(id);
    // A run on another replica stops at its next renewal, which the
    // store's notification of the delete brings forward.
    RemoveJobFiles(id);
  }
  hub_->Forget(id);
  LogJob(spdlog::level::info, id, "deleted");
  lock.unlock();
  RefreshGauges();
  return OkStatus();
}

void Scheduler::ForgetQueuedLocked(const std::string& id) {
  queue_.erase(std::remove(queue_.begin(), queue_.end(), id), queue_.end());
  queued_options_.erase(id);
}

Status Scheduler::AdmitCost(const pb::JobOptions& options,
                            const CaptureShape& shape) const {
  return Admit(options, shape, runner_->model(), AdmissionLimitsFor(config_));
}

void Scheduler::Decorate(pb::Job* job) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (const auto runs = RunsOfLocked(job->id()); !runs.empty()) {
      // The newest attempt's; taken by a worker that has not published its
      // first estimate yet.
      const RunningJob& run = *runs.back();
      const double live = run.live.eta_seconds();
      job->set_eta_seconds(
          live >= 0 ? live
                    : eta_->EstimateJobSeconds(job->options(), run.shape));
      *job->mutable_progress() = run.live.progress();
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

double Scheduler::SecondsSinceProgress() const {
  std::lock_guard<std::mutex> lock(mu_);
  double quiet = 0;
  for (const auto& [key, run] : running_) {
    quiet = std::max(quiet, run->live.seconds_quiet());
  }
  return quiet;
}

double Scheduler::QueuedEtaLocked(const std::string& id, int* position) const {
  // The workers as they free up: first after the rest of the runs in
  // progress, then each job ahead takes the worker free first, and this
  // job's own run follows on the next one.
  std::vector<double> free_at(std::max(1, config_.workers), 0.0);
  for (const auto& [key, run] : running_) {
    *std::min_element(free_at.begin(), free_at.end()) +=
        std::max(0.0, run->live.eta_seconds());
  }
  *position = 0;
  for (const std::string& q : queue_) {
    auto opts = queued_options_.find(q);
    const double est = opts == queued_options_.end()
                           ? 0
                           : eta_->EstimateJobSeconds(opts->second.options,
                                                      opts->second.shape);
    double& next_free = *std::min_element(free_at.begin(), free_at.end());
    if (q == id) return next_free + est;
    next_free += est;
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
  // Only the metrics leader exports the store's job counts and queue (which
  // autoscaling reads, deploy/kubernetes/scale-out/); other replicas export
  // zeros, so that a sum over replicas counts each job once.
  StatusOr<bool> held = store_->HoldMetricsLeadership();
  const bool leader = held.ok() && *held;
  metrics_->metrics_leader().Set(leader ? 1 : 0);
  last_gauge_refresh_ = std::chrono::steady_clock::now();
  auto counts = store_->CountByState("");
  if (!counts.ok()) return;
  const double share = leader ? 1 : 0;
  metrics_->queue_depth().Set(share *
                              static_cast<double>((*counts)[pb::QUEUED]));
  for (auto& [state, n] : *counts) {
    std::string name = StateName(state);
    for (char& c : name) c = static_cast<char>(tolower(c));
    metrics_->jobs(name).Set(share * static_cast<double>(n));
  }
}

void Scheduler::RemoveJobFiles(const std::string& id) {
  RemoveTree(PathsFor(config_.data_dir, id).dir);
}

std::vector<std::shared_ptr<Scheduler::RunningJob>> Scheduler::RunsOfLocked(
    const std::string& id) {
  std::vector<std::shared_ptr<RunningJob>> runs;
  for (auto it = running_.lower_bound({id, 0});
       it != running_.end() && it->first.first == id; ++it) {
    runs.push_back(it->second);
  }
  return runs;
}

void Scheduler::WorkerLoop() {
  // Between claims a worker sleeps until the store announces a change,
  // polling as the fallback.
  constexpr auto kClaimPoll = std::chrono::milliseconds(500);
  int64_t generation = store_->WaitForChange(-1, std::chrono::milliseconds(0));
  bool claim_failing = false;
  while (true) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (stopping_ || draining_) return;
    }
    StatusOr<std::optional<JobRecord>> claimed =
        store_->Claim(leases_->lease_ms());
    if (!claimed.ok() && !claim_failing) {
      spdlog::warn("cannot claim jobs: {}", claimed.status().message());
    }
    claim_failing = !claimed.ok();
    if (!claimed.ok() || !*claimed) {
      const int64_t seen = generation;
      generation = store_->WaitForChange(generation, kClaimPoll);
      // Jobs came or went; or, now and then, a leader may have gone.
      if (generation != seen ||
          std::chrono::steady_clock::now() - last_gauge_refresh_.load() >=
              kGaugeRefresh) {
        RefreshGauges();
      }
      continue;
    }
    const std::string id = (*claimed)->job.id();
    const RunKey key(id, (*claimed)->job.attempts());
    auto run = std::make_shared<RunningJob>();
    bool shape_known = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (auto q = queued_options_.find(id); q != queued_options_.end()) {
        run->shape = q->second.shape;
        shape_known = true;
      }
      ForgetQueuedLocked(id);
      running_[key] = run;
      if (stopping_) run->token.Cancel();  // claimed as shutdown began
    }
    if (!shape_known) run->shape = InputShape((*claimed)->job);
    leases_->Track({id, key.second}, [this, key](LeaseKeeper::Verdict v) {
      OnLeaseVerdict(key, v);
    });
    metrics_->WorkerStarted();
    // The worker thread's wall: the runner returns Status, but the
    // bookkeeping around it must not end the process either.
    const auto execute = [&] {
      Execute(std::move(**claimed), run);
      return OkStatus();
    };
    if (Status s = CatchAll("worker", execute); !s.ok()) {
      LogJob(spdlog::level::err, id, "{}", s.ToString());
    }
    ReleaseFreeHeap();  // the job's memory is freed by now
    metrics_->WorkerFinished();
    leases_->Untrack({id, key.second});
    {
      std::lock_guard<std::mutex> lock(mu_);
      running_.erase(key);
    }
    drain_cv_.notify_all();
    RefreshGauges();
  }
}

void Scheduler::Execute(JobRecord r, const std::shared_ptr<RunningJob>& run) {
  const std::string id = r.job.id();
  // Only after the claim committed RUNNING: a death in between finds the
  // previous run's mark and counts no crash.
  if (Status s = PrepareAttempt(config_.data_dir, id, r.job.attempts());
      !s.ok()) {
    LogJob(spdlog::level::warn, id, "{}", s.ToString());
  }
  if (run->token.cancelled()) {  // cancelled between claim and start
    std::lock_guard<std::mutex> lock(mu_);
    if (run->deleted) {
      RemoveJobFiles(id);
      return;
    }
    if (run->user_cancelled) {
      if (Status s = Transition(&r, pb::CANCELLED, "cancelled"); !s.ok()) {
        LogJob(spdlog::level::err, id, "cannot record cancel: {}",
               s.ToString());
      }
      return;
    }
  }
  // Limits may have changed since the job was accepted (a restart with
  // other flags): what cannot fit now is not started.
  if (Status fits = AdmitCost(r.job.options(), run->shape); !fits.ok()) {
    std::lock_guard<std::mutex> lock(mu_);
    r.job.set_error(std::string(StatusCodeName(fits.code())) + ": " +
                    HumanMessage(fits));
    r.job.set_error_code(pb::JOB_ERROR_RESOURCE_EXHAUSTED);
    if (Status s = Transition(&r, pb::FAILED, r.job.error()); !s.ok()) {
      LogJob(spdlog::level::err, id, "cannot record outcome: {}", s.ToString());
    }
    return;
  }
  Run(std::move(r), run);
}

Status Scheduler::Transition(JobRecord* r, pb::JobState to,
                             const std::string& message, double eta_seconds,
                             const JobStore::BeforeCommit& before_commit) {
  r->job.set_state(to);
  if (IsTerminal(to)) r->job.set_finished_unix_ms(NowUnixMs());
  MG_RETURN_IF_ERROR(store_->Update(*r, before_commit));
  // Nothing resumes an ended job: its checkpoints go (a stale run's folder
  // goes when that run ends, EndStaleAttempt).
  if (IsTerminal(to)) RemoveAttempts(config_.data_dir, r->job.id());
  Announce(*r, message, eta_seconds);
  return OkStatus();
}

void Scheduler::Announce(const JobRecord& r, const std::string& message,
                         double eta_seconds) {
  const pb::JobState state = r.job.state();
  if (IsTerminal(state)) {
    std::string outcome = StateName(state);
    for (char& c : outcome) c = static_cast<char>(tolower(c));
    metrics_->jobs_finished(outcome).Increment();
    // Before the event: a client that saw the job end scrapes counts that
    // include it.
    RefreshGauges();
  }
  PublishState(r, message, eta_seconds);
  LogJob(state == pb::FAILED ? spdlog::level::warn : spdlog::level::info,
         r.job.id(), "{}", message.empty() ? StateName(state) : message);
}

void Scheduler::OnLeaseVerdict(const RunKey& key,
                               LeaseKeeper::Verdict verdict) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = running_.find(key);
  if (it == running_.end()) return;
  const std::string& id = key.first;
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
  // The engine's copy runs under the capped budget; the record keeps what
  // the client asked.
  JobRecord capped = r;
  capped.job.mutable_options()->set_time_budget_s(
      EffectiveTimeBudget(r.job.options(), AdmissionLimitsFor(config_)));
  StatusOr<JobRunResult> result = runner_->Run(capped, &progress, &run->token);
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
  if (run->lease_lost) {
    // The lease's holder commits, not this run, which touches only its own
    // attempt folder.
    lock.unlock();
    EndStaleAttempt(store_, config_.data_dir, id, r.job.attempts());
    return;
  }
  if (run->token.cancelled() && !run->user_cancelled) {
    // Shutdown: the record goes back to QUEUED; the checkpoint resumes it.
    if (Status s = Transition(&r, pb::QUEUED,
                              "interrupted by shutdown; stays queued and "
                              "resumes from its checkpoint");
        !s.ok()) {
      LogJob(spdlog::level::err, id, "cannot requeue: {}", s.ToString());
    }
    return;
  }
  pb::JobState outcome;
  if (result.ok()) {
    outcome = pb::SUCCEEDED;
    r.job.set_summary_json(result->summary_json);
    r.cache_key = RekeyForModel(r.cache_key, model_fingerprint_);
    metrics_->nonfinite_events().Increment(result->nonfinite_events);
  } else if (run->user_cancelled) {
    outcome = pb::CANCELLED;
  } else {
    outcome = pb::FAILED;
    r.job.set_error(result.status().ToString());
    r.job.set_error_code(
        JobErrorCodeFor(result.status(), failed_stage,
                        NeedsModel(NormalizeJobOptions(r.job.options())) &&
                            model_fingerprint_.empty()));
  }
  const int attempt = r.job.attempts();
  const bool promote = outcome == pb::SUCCEEDED;
  r.stored_bytes =
      BytesAfterCommit(config_.data_dir, id, promote ? attempt : 0);
  const std::string message =
      outcome == pb::FAILED
          ? r.job.error()
          : (outcome == pb::SUCCEEDED ? "succeeded" : "cancelled");
  // The results reach output/ inside the fenced commit: a run whose lease
  // is gone moves nothing.
  const auto promote_output = [&] {
    return promote ? PromoteOutput(config_.data_dir, id, attempt) : OkStatus();
  };
  if (Status s = Transition(&r, outcome, message, 0, promote_output); !s.ok()) {
    // The lease went to another replica meanwhile (its run commits), or the
    // job was deleted through one: this run is stale now.
    LogJob(spdlog::level::err, id, "cannot record outcome: {}", s.ToString());
    EndStaleAttempt(store_, config_.data_dir, id, attempt);
    return;
  }
  metrics_->job_duration().Observe(seconds);
  metrics_->job_run(method).Observe(seconds);
  LogJob(spdlog::level::info, id, "the run took {:.1f} s", seconds);
}

}  // namespace mg::server
