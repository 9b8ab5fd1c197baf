// JobProgress turns engine progress into watch events (warnings only for
// what the engine marks as one), keeps the live progress GetJob shows, and
// teaches the ETA a completed run's stage profile (server/jobs/eta.h).
#include "server/jobs/job_progress.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>
#include <vector>

namespace mg::server {
namespace {

std::vector<pb::JobEvent> Drain(EventHub& hub) {
  auto sub = hub.Subscribe("j");
  std::vector<pb::JobEvent> out;
  pb::JobEvent e;
  while (sub && sub->Next(&e, std::chrono::milliseconds(50)) ==
                    Subscription::Result::kEvent) {
    out.push_back(e);
  }
  return out;
}

ProgressEvent Step(const char* stage, int iteration, int budget) {
  ProgressEvent e;
  e.kind = ProgressKind::kStep;
  e.stage = stage;
  e.resolution = 32;
  e.iteration = iteration;
  e.budget = budget;
  return e;
}

pb::JobOptions Options() {
  pb::JobOptions o;
  o.set_method(pb::PERPIXEL);
  o.set_iterations(4);
  return o;
}

TEST(JobProgress, OnlyEngineWarningsAreWarnings) {
  EventHub hub;
  ServiceMetrics metrics("test");
  EtaEstimator eta;
  LiveProgress live;
  JobProgress progress("j", Options(), &hub, &metrics, &eta, &live);
  ProgressEvent recovery;
  recovery.kind = ProgressKind::kWarning;
  recovery.stage = "optimise";
  recovery.message = "non-finite step: restored last good state, lr halved";
  ProgressEvent done;
  done.kind = ProgressKind::kDone;
  done.stage = "done";
  done.summary_json = R"({"method":"perpixel","nonfinite_events":0})";
  progress.OnProgress(recovery);
  progress.OnProgress(done);
  progress.Finish(true);
  const std::vector<pb::JobEvent> events = Drain(hub);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].kind(), pb::WARNING);
  EXPECT_EQ(events[1].kind(), pb::PROGRESS);
  EXPECT_EQ(events[1].stage(), "done");
}

// On a fresh server the decode and write stages have no estimate of their
// own: their events carry the run's latest estimate, not "0 s left".
TEST(JobProgress, AStageWithoutAnEstimateKeepsTheLatestOne) {
  EventHub hub;
  ServiceMetrics metrics("test");
  EtaEstimator eta;
  LiveProgress live;
  live.set_eta_seconds(7.5);  // the scheduler's estimate at the run's start
  JobProgress progress("j", Options(), &hub, &metrics, &eta, &live);
  ProgressEvent decode;
  decode.kind = ProgressKind::kStage;
  decode.stage = "decode";
  progress.OnProgress(decode);
  const std::vector<pb::JobEvent> events = Drain(hub);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].stage(), "decode");
  EXPECT_DOUBLE_EQ(events[0].eta_seconds(), 7.5);
  EXPECT_DOUBLE_EQ(live.eta_seconds(), 7.5);
}

TEST(JobProgress, LiveProgressFollowsTheSteps) {
  EventHub hub;
  ServiceMetrics metrics("test");
  EtaEstimator eta;
  LiveProgress live;
  JobProgress progress("j", Options(), &hub, &metrics, &eta, &live);
  progress.OnProgress(Step("optimise", 3, 4));
  EXPECT_EQ(live.progress().stage(), "optimise");
  EXPECT_EQ(live.progress().iteration(), 3);
  EXPECT_EQ(live.progress().budget(), 4);
}

// A first run of 40 ms of "optimise" then 20 ms of "write", on a clock the
// test moves: the second run of the same options (another seed) is timed by
// that profile at every event, where the first run had only the engine's
// estimate.
TEST(JobProgress, ASecondRunIsTimedByTheFirstRunsProfile) {
  EventHub hub;
  ServiceMetrics metrics("test");
  EtaEstimator eta;
  JobProgress::Clock::time_point now{};
  auto pass = [&](int ms) { now += std::chrono::milliseconds(ms); };
  auto run = [&](uint64_t seed, std::vector<double>* etas) {
    pb::JobOptions o = Options();
    o.set_seed(seed);
    LiveProgress live;
    JobProgress progress("j", o, &hub, &metrics, &eta, &live,
                         [&] { return now; });
    ProgressEvent optimise;
    optimise.kind = ProgressKind::kStage;
    optimise.stage = "optimise";
    optimise.resolution = 32;  // as its steps
    progress.OnProgress(optimise);
    for (int i = 1; i <= 4; ++i) {
      pass(10);  // a step's event comes when it is done
      progress.OnProgress(Step("optimise", i, 4));
      etas->push_back(live.eta_seconds());
    }
    ProgressEvent write;
    write.kind = ProgressKind::kStage;
    write.stage = "write";
    progress.OnProgress(write);
    etas->push_back(live.eta_seconds());
    pass(20);
    progress.Finish(true);
  };
  std::vector<double> first, second;
  run(1, &first);
  EXPECT_LT(first.front(), 0);  // no engine estimate, no profile: unknown
  // The whole first run, seed ignored.
  EXPECT_NEAR(eta.EstimateJobSeconds(Options()), 0.060, 1e-9);
  run(2, &second);
  // At the first run's pace: after step k of 4, 4 - k steps of 10 ms and
  // the write's 20 ms remain; at the write only the write does.
  for (int k = 1; k <= 4; ++k) {
    EXPECT_NEAR(second[k - 1], 0.010 * (4 - k) + 0.020, 1e-9) << "step " << k;
  }
  EXPECT_NEAR(second[4], 0.020, 1e-9);
}

}  // namespace
}  // namespace mg::server
