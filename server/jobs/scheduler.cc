#include "server/jobs/scheduler.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "server/jobs/cache_key.h"
#include "server/jobs/job_options.h"
#include "server/jobs/job_paths.h"
#include "server/jobs/job_progress.h"
#include "server/util/clock.h"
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
      model_fingerprint_(std::move(model_fingerprint)) {}

Scheduler::~Scheduler() { Shutdown(); }

Status Scheduler::Recover() {
  RemoveTree(config_.data_dir + "/staging");
  JobQuery pending_query;
  pending_query.states = {pb::QUEUED, pb::RUNNING};
  pending_query.oldest_first = true;
  MG_ASSIGN_OR_RETURN(std::vector<JobRecord> pending,
                      store_->List(pending_query));
  std::lock_guard<std::mutex> lock(mu_);
  for (JobRecord& r : pending) {
    std::string note = "queued (recovered after restart)";
    if (r.job.state() == pb::RUNNING) {
      r.job.set_state(pb::QUEUED);
      MG_RETURN_IF_ERROR(store_->Update(r));
      note = fs::exists(PathsFor(config_.data_dir, r.job.id()).checkpoint)
                 ? "interrupted run will resume from its checkpoint"
                 : "interrupted run will restart";
      spdlog::info("job {}: {}", r.job.id(), note);
    }
    queue_.push_back(r.job.id());
    queued_options_[r.job.id()] = r.job.options();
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
  for (auto& [id, run] : running_) {
    spdlog::info("job {}: interrupted by shutdown; stays queued", id);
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
  return static_cast<int64_t>(queue_.size());
}

Status Scheduler::CheckCapacity(const std::string& tenant,
                                int64_t incoming_bytes) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!accepting_) {
    return Status(StatusCode::kUnavailable,
                  "server is shutting down; retry against another replica or "
                  "after the restart");
  }
  if (CountQueued() >= config_.queue_limit) {
    return ResourceExhaustedError("queue is full (" +
                                  std::to_string(config_.queue_limit) +
                                  " jobs waiting); retry later");
  }
  if (config_.tenant_max_queued > 0) {
    MG_ASSIGN_OR_RETURN(auto counts, store_->CountByState(tenant));
    int64_t active = counts[pb::QUEUED] + counts[pb::RUNNING];
    if (active >= config_.tenant_max_queued) {
      return ResourceExhaustedError(
          "tenant quota: " + std::to_string(active) +
          " jobs queued or running (limit " +
          std::to_string(config_.tenant_max_queued) +
          "); wait for some to finish or cancel them");
    }
  }
  if (config_.tenant_max_bytes > 0) {
    MG_ASSIGN_OR_RETURN(int64_t stored, store_->StoredBytes(tenant));
    if (stored + incoming_bytes > config_.tenant_max_bytes) {
      return ResourceExhaustedError(
          "tenant storage quota: " + std::to_string(stored) +
          " bytes stored + " + std::to_string(incoming_bytes) +
          " uploaded exceeds " + std::to_string(config_.tenant_max_bytes) +
          "; delete old jobs first");
    }
  }
  return OkStatus();
}

Status Scheduler::Accept(JobRecord* record) {
  std::unique_lock<std::mutex> lock(mu_);
  bool queued = record->job.state() == pb::QUEUED;
  if (queued && CountQueued() >= config_.queue_limit) {
    return ResourceExhaustedError("queue is full; retry later");
  }
  MG_RETURN_IF_ERROR(store_->Insert(record));
  if (queued) {
    queue_.push_back(record->job.id());
    queued_options_[record->job.id()] = record->job.options();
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
  return OkStatus();
}

StatusOr<JobRecord> Scheduler::Cancel(const std::string& id) {
  std::unique_lock<std::mutex> lock(mu_);
  MG_ASSIGN_OR_RETURN(JobRecord r, store_->Get(id));
  if (auto it = running_.find(id); it != running_.end()) {
    it->second->user_cancelled = true;
    it->second->token.Cancel();
    spdlog::info("job {}: cancel requested while running", id);
    return r;  // the worker records CANCELLED at the next step
  }
  if (r.job.state() == pb::QUEUED) {
    queue_.erase(std::remove(queue_.begin(), queue_.end(), id), queue_.end());
    queued_options_.erase(id);
    metrics_->queue_depth().Set(static_cast<double>(queue_.size()));
    r.job.set_state(pb::CANCELLED);
    r.job.set_finished_unix_ms(NowUnixMs());
    MG_RETURN_IF_ERROR(store_->Update(r));
    metrics_->jobs_finished("cancelled").Increment();
    PublishState(r, "cancelled while queued", 0);
    spdlog::info("job {}: cancelled while queued", id);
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
    RemoveJobFiles(id);
  }
  MG_RETURN_IF_ERROR(store_->Delete(id));
  hub_->Forget(id);
  spdlog::info("job {}: deleted", id);
  lock.unlock();
  RefreshGauges();
  return OkStatus();
}

void Scheduler::Decorate(pb::Job* job) {
  std::lock_guard<std::mutex> lock(mu_);
  if (auto it = running_.find(job->id()); it != running_.end()) {
    job->set_eta_seconds(it->second->eta_seconds.load());
  } else if (job->state() == pb::QUEUED) {
    int position = 0;
    double eta = QueuedEtaLocked(job->id(), &position);
    // Not in the queue any more: a worker has just taken it.
    job->set_eta_seconds(eta >= 0 ? eta
                                  : eta_->EstimateJobSeconds(job->options()));
    job->set_queue_position(position);
  }
}

double Scheduler::QueuedEtaLocked(const std::string& id, int* position) const {
  // Jobs ahead share the workers; this job's own run comes after them.
  double ahead = 0;
  *position = 0;
  for (const std::string& q : queue_) {
    auto opts = queued_options_.find(q);
    double est = opts == queued_options_.end()
                     ? 0
                     : eta_->EstimateJobSeconds(opts->second);
    if (q == id) return ahead / std::max(1, config_.workers) + est;
    ahead += est;
    ++*position;
  }
  return -1;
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
  auto counts = store_->CountByState("");
  if (!counts.ok()) return;
  for (auto& [state, n] : *counts) {
    std::string name = StateName(state);
    for (char& c : name) c = static_cast<char>(tolower(c));
    metrics_->jobs(name).Set(static_cast<double>(n));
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
      queued_options_.erase(id);
      running_[id] = run;
      metrics_->queue_depth().Set(static_cast<double>(queue_.size()));
    }
    metrics_->workers_busy().Increment();
    Execute(id, run);
    metrics_->workers_busy().Decrement();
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
    spdlog::error("job {}: cannot load record: {}", id,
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
      spdlog::error("job {}: cannot record cancel: {}", id, s.ToString());
    }
    metrics_->jobs_finished("cancelled").Increment();
    PublishState(r, "cancelled", 0);
    return;
  }
  r.job.set_state(pb::RUNNING);
  r.job.set_started_unix_ms(NowUnixMs());
  r.job.set_attempts(r.job.attempts() + 1);
  if (Status s = store_->Update(r); !s.ok()) {
    spdlog::error("job {}: cannot mark running: {}", id, s.ToString());
    return;
  }
  RefreshGauges();
  double estimate = eta_->EstimateJobSeconds(r.job.options());
  run->eta_seconds.store(estimate);
  PublishState(r, "running (attempt " + std::to_string(r.job.attempts()) + ")",
               estimate);
  spdlog::info("job {}: running {} (attempt {}, tenant {})", id,
               MethodName(NormalizeJobOptions(r.job.options()).method()),
               r.job.attempts(), r.tenant);

  JobProgress progress(id, NormalizeJobOptions(r.job.options()).method(), hub_,
                       metrics_, eta_, &run->eta_seconds);
  auto t0 = std::chrono::steady_clock::now();
  StatusOr<JobRunResult> result = runner_->Run(r, &progress, &run->token);
  progress.Finish();
  double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();

  std::unique_lock<std::mutex> lock(mu_);
  if (run->deleted) {
    RemoveJobFiles(id);
    return;
  }
  if (run->token.cancelled() && !run->user_cancelled) {
    // Shutdown: the record goes back to QUEUED; the checkpoint resumes it.
    r.job.set_state(pb::QUEUED);
    if (Status s = store_->Update(r); !s.ok()) {
      spdlog::error("job {}: cannot requeue: {}", id, s.ToString());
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
    outcome = "failed";
  }
  r.stored_bytes = TreeBytes(PathsFor(config_.data_dir, id).dir);
  if (Status s = store_->Update(r); !s.ok()) {
    spdlog::error("job {}: cannot record outcome: {}", id, s.ToString());
  }
  metrics_->jobs_finished(outcome).Increment();
  metrics_->job_duration().Observe(seconds);
  PublishState(r, outcome == "failed" ? r.job.error() : outcome, 0);
  if (outcome == "failed") {
    spdlog::warn("job {}: failed after {:.1f} s: {}", id, seconds,
                 r.job.error());
  } else {
    spdlog::info("job {}: {} after {:.1f} s", id, outcome, seconds);
  }
}

}  // namespace mg::server
