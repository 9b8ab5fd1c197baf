// The shared job store's costs (docs/deploy.md, "Scale-out"): claim latency
// with one or more claimers, and the events per second the event log
// takes in batches. Needs a PostgreSQL to write to:
//   MG_BENCH_PG_URL=postgresql://USER@HOST:PORT/DB gbench_job_store
// Every run clears the database's mgserve tables first.
#include <benchmark/benchmark.h>

#include <atomic>
#include <cstdlib>
#include <memory>
#include <string>

#include "server/store/pg_job_store.h"

namespace mg::server {
namespace {

constexpr int64_t kLeaseMs = 60'000;

std::string Url() {
  const char* url = std::getenv("MG_BENCH_PG_URL");
  return url ? url : "";
}

std::unique_ptr<PgJobStore> OpenOrSkip(benchmark::State& state,
                                       const std::string& replica) {
  if (Url().empty()) {
    state.SkipWithError("set MG_BENCH_PG_URL to a PostgreSQL database");
    return nullptr;
  }
  auto store = PgJobStore::Open(Url(), replica);
  if (!store.ok()) {
    state.SkipWithError(store.status().ToString().c_str());
    return nullptr;
  }
  return std::move(store).value();
}

void Queue(PgJobStore* store, const std::string& id) {
  JobRecord r;
  r.job.set_id(id);
  r.job.set_state(pb::QUEUED);
  r.job.mutable_options()->set_iterations(100);
  r.tenant = "bench";
  (void)store->Insert(&r);
}

std::atomic<int64_t> next_id{0};

// One claim (lock, mark RUNNING, commit) per iteration; with N threads, N
// replicas claim from one queue at once (SKIP LOCKED keeps them apart).
constexpr int kClaimsPerThread = 300;
void BM_Claim(benchmark::State& state) {
  auto store =
      OpenOrSkip(state, "bench-" + std::to_string(state.thread_index()));
  if (!store) return;
  if (state.thread_index() == 0) {  // the threads start after this
    for (int i = 0; i < kClaimsPerThread * state.threads(); ++i) {
      Queue(store.get(), "c" + std::to_string(next_id++));
    }
  }
  for (auto _ : state) {
    auto claimed = store->Claim(kLeaseMs);
    if (!claimed.ok() || !claimed->has_value()) {
      state.SkipWithError("claim found nothing");
      break;
    }
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Claim)
    ->Threads(1)
    ->Threads(4)
    ->Iterations(kClaimsPerThread)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Events appended per second in batches of range(0) events over
// range(1) running jobs (one flush of the event log of one replica).
void BM_AppendEvents(benchmark::State& state) {
  auto store = OpenOrSkip(state, "bench-events");
  if (!store) return;
  const int batch = static_cast<int>(state.range(0));
  const int jobs = static_cast<int>(state.range(1));
  std::vector<std::string> ids;
  for (int j = 0; j < jobs; ++j) {
    ids.push_back("e" + std::to_string(next_id++));
    Queue(store.get(), ids.back());
  }
  pb::JobEvent e;
  e.set_kind(pb::PROGRESS);
  e.set_stage("optimise");
  e.set_message("step");
  std::vector<std::pair<std::string, pb::JobEvent>> events;
  for (int i = 0; i < batch; ++i) events.emplace_back(ids[i % jobs], e);
  for (auto _ : state) {
    if (!store->AppendEvents(events).ok()) {
      state.SkipWithError("append failed");
      break;
    }
  }
  state.SetItemsProcessed(state.iterations() * batch);
}
BENCHMARK(BM_AppendEvents)
    ->Args({1, 1})
    ->Args({20, 20})
    ->Args({200, 100})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mg::server

BENCHMARK_MAIN();
