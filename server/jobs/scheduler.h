// The job lifecycle: accepts jobs into the durable store, whose jobs table
// is the queue (server/store/job_store.h), runs what its workers claim, and
// owns every state transition (QUEUED -> RUNNING -> SUCCEEDED | FAILED |
// CANCELLED), its event and its metrics. One code path for both stores.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "server/config.h"
#include "server/events/event_hub.h"
#include "server/jobs/admission.h"
#include "server/jobs/eta.h"
#include "server/jobs/job_progress.h"
#include "server/jobs/job_runner.h"
#include "server/jobs/lease_keeper.h"
#include "server/metrics/service_metrics.h"
#include "server/store/job_store.h"

namespace mg::server {

class Scheduler {
 public:
  // model_fingerprint: the loaded model's files (ServiceDeps), which key
  // the cached results of the jobs it runs.
  Scheduler(const ServerConfig& config, JobStore* store, EventHub* hub,
            ServiceMetrics* metrics, EtaEstimator* eta, const JobRunner* runner,
            std::string model_fingerprint);
  ~Scheduler();

  // Start-up: runs of dead servers go back to QUEUED (they resume from
  // their checkpoint) or are quarantined, and this server's stale staging
  // and folders without a committed record are removed.
  Status Recover();
  void Start();
  // Stops accepting, lets running jobs finish for the grace period, then
  // interrupts them; interrupted jobs stay QUEUED in the store for the next
  // start.
  void Shutdown();

  // RESOURCE_EXHAUSTED when the queue or the tenant's quota has no room for
  // a job of `incoming_bytes`; UNAVAILABLE while shutting down.
  Status CheckCapacity(const std::string& tenant, int64_t incoming_bytes);
  // Commits `record` (QUEUED, or SUCCEEDED for a cache hit) and enqueues it.
  // Quotas and the idempotency key are decided at the commit; false: a job
  // of the tenant already holds the key and *record is now that job.
  StatusOr<bool> Accept(JobRecord* record);
  // Every state: queued jobs end at once, running ones at their next step,
  // finished ones are returned unchanged.
  StatusOr<JobRecord> Cancel(const std::string& id);
  // Cancels if needed and removes the record and every file of the job.
  Status Delete(const std::string& id);

  // Admission by cost (admission.h) with this server's limits and model.
  Status AdmitCost(const pb::JobOptions& options,
                   const CaptureShape& shape) const;
  // Fills the live fields of a stored job (queue position, ETA).
  void Decorate(pb::Job* job);
  // The longest any running job has gone without a progress event, in
  // seconds; 0 when none runs (readiness, server/app/readiness.h).
  double SecondsSinceProgress() const;
  bool accepting() const;

 private:
  struct RunningJob {
    CancelToken token;
    bool user_cancelled = false;  // vs. interrupted by shutdown
    bool deleted = false;
    bool lease_lost = false;  // another replica may run it now
    LiveProgress live;        // ETA and stage, for GetJob and ListJobs
    CaptureShape shape;       // of its upload, read once (InputShape)
  };

  // A run on this server: (job id, attempt). Two attempts of one job may
  // run here at once, the older one's lease lost and its run not yet
  // stopped; each keeps its own state, lease and folder.
  using RunKey = std::pair<std::string, int>;

  // Claims jobs from the store and runs them until shutdown.
  void WorkerLoop();
  // For a job whose server died while running it: counts the crash from
  // its progress mark and quarantines it at --max-crashes
  // (server/jobs/quarantine.h).
  bool QuarantineIfCrashed(JobRecord* record) const;
  void OnLeaseVerdict(const RunKey& key, LeaseKeeper::Verdict verdict);
  // Starts a claimed job unless it was cancelled or no longer fits the
  // limits, then runs it.
  void Execute(JobRecord r, const std::shared_ptr<RunningJob>& run);
  // Runs a RUNNING job and commits its outcome.
  void Run(JobRecord r, const std::shared_ptr<RunningJob>& run);
  // The one way this server changes a job's state: sets `to` (and the
  // finish time when terminal), commits *r (running `before_commit` inside
  // the commit, JobStore::Update) and then Announces it; a job that ended
  // loses its attempt folders. When the commit fails nothing else happens.
  Status Transition(JobRecord* r, pb::JobState to, const std::string& message,
                    double eta_seconds = 0,
                    const JobStore::BeforeCommit& before_commit = {});
  // What follows every committed change of state, the store's own (claims,
  // RequeueExpired) included: the event, the outcome's metric, the log.
  void Announce(const JobRecord& r, const std::string& message,
                double eta_seconds);
  // Drops a job from the ETA view of the queue (queue_).
  void ForgetQueuedLocked(const std::string& id);
  void PublishState(const JobRecord& record, const std::string& message,
                    double eta_seconds);
  void RefreshGauges();
  void RemoveJobFiles(const std::string& id);
  // The runs of job `id` on this server, oldest attempt first.
  std::vector<std::shared_ptr<RunningJob>> RunsOfLocked(const std::string& id);
  // A queued job's place in queue_ and the seconds until it ends: the rest
  // of the runs in progress and the jobs ahead, on --workers workers; -1
  // when it is not in queue_.
  double QueuedEtaLocked(const std::string& id, int* position) const;
  // The shape of `job`'s committed upload (the plan of an unseen
  // configuration reads its photo size).
  // Reads the upload's image headers: call without mu_ held, once a job.
  CaptureShape InputShape(const pb::Job& job) const;

  const ServerConfig config_;
  JobStore* store_;
  EventHub* hub_;
  ServiceMetrics* metrics_;
  EtaEstimator* eta_;
  const JobRunner* runner_;
  const std::string model_fingerprint_;
  std::unique_ptr<LeaseKeeper> leases_;

  mutable std::mutex mu_;
  std::condition_variable drain_cv_;  // shutdown waits for running jobs
  // The jobs this server accepted or recovered, in submission order: what
  // queue positions and ETAs are estimated from. The store's claim decides
  // what runs next.
  std::deque<std::string> queue_;
  // For ETAs: a queued job's options and the shape of its upload.
  struct QueuedJob {
    pb::JobOptions options;
    CaptureShape shape;
  };
  std::map<std::string, QueuedJob> queued_options_;
  std::map<RunKey, std::shared_ptr<RunningJob>> running_;
  bool accepting_ = true;
  bool draining_ = false;  // no new job starts
  bool stopping_ = false;  // workers exit
  std::vector<std::thread> workers_;
  // Idle workers refresh the gauges at least this often, so that another
  // replica takes over from a metrics leader that died.
  static constexpr auto kGaugeRefresh = std::chrono::seconds(5);
  std::atomic<std::chrono::steady_clock::time_point> last_gauge_refresh_{};
};

}  // namespace mg::server
