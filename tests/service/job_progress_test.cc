// JobProgress turns engine progress into watch events: warnings only for
// what the engine means as one, not for the summary the "done" event carries.
#include "server/jobs/job_progress.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <vector>

namespace mg::server {
namespace {

std::vector<pb::JobEvent> Forward(const std::vector<ProgressEvent>& events) {
  EventHub hub;
  ServiceMetrics metrics("test");
  EtaEstimator eta;
  std::atomic<double> latest_eta{0};
  JobProgress progress("j", pb::PERPIXEL, &hub, &metrics, &eta, &latest_eta);
  for (const ProgressEvent& e : events) progress.OnProgress(e);
  progress.Finish();
  auto sub = hub.Subscribe("j");
  std::vector<pb::JobEvent> out;
  pb::JobEvent e;
  while (sub && sub->Next(&e, std::chrono::milliseconds(50)) ==
                    Subscription::Result::kEvent) {
    out.push_back(e);
  }
  return out;
}

TEST(JobProgress, SummaryIsNoWarningANonFiniteRecoveryIs) {
  ProgressEvent recovery;
  recovery.stage = "optimise";
  recovery.message = "non-finite step: restored last good state, lr halved";
  ProgressEvent done;
  done.stage = "done";
  done.iteration = 5;
  done.message = R"({"method":"perpixel","nonfinite_events":0})";
  const std::vector<pb::JobEvent> events = Forward({recovery, done});
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].kind(), pb::WARNING);
  EXPECT_EQ(events[1].kind(), pb::PROGRESS);
  EXPECT_EQ(events[1].stage(), "done");
}

}  // namespace
}  // namespace mg::server
