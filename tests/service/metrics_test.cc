// /metrics has every contract metric from start-up and passes
// `promtool check metrics`; /healthz and /readyz answer.
#include <gtest/gtest.h>
#include <httplib.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "tests/service/harness.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

TEST(Metrics, ExposedAndValidByPromtool) {
  const std::string root = MakeTempDir("mg-metrics-");
  WriteSyntheticCapture(root + "/capture", 3, 32);
  ServerProcess server(root + "/data");
  ASSERT_TRUE(server.Start()) << server.log_path();
  httplib::Client http("127.0.0.1", server.metrics_port());

  auto health = http.Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  auto ready = http.Get("/readyz");
  ASSERT_TRUE(ready);
  EXPECT_EQ(ready->status, 200);

  // Run one job so histograms and counters have samples too.
  auto stub = server.Stub();
  pb::Job job;
  ASSERT_TRUE(
      SubmitCapture(stub.get(), root + "/capture", PerPixel(5, 32), &job).ok());
  ASSERT_TRUE(WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 60));

  auto res = http.Get("/metrics");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200);
  const std::string& text = res->body;
  for (const char* name :
       {"mg_jobs{state=\"queued\"}", "mg_jobs{state=\"succeeded\"} 1",
        "mg_jobs_finished_total{outcome=\"succeeded\"} 1",
        "mg_jobs_finished_total{outcome=\"cancelled\"} 0", "mg_queue_depth",
        "mg_workers 1", "mg_workers_busy", "mg_job_duration_seconds_bucket",
        "mg_job_duration_seconds_count 1", "mg_stage_duration_seconds_bucket",
        "mg_optimizer_iterations_total", "mg_optimizer_step_seconds_bucket",
        "mg_nonfinite_events_total",
        "mg_grpc_requests_total{code=\"OK\",method=\"SubmitJob\"} 1",
        "mg_upload_bytes_total", "# TYPE mg_job_loss gauge",
        "mg_build_info{model_hash="}) {  // labels sorted by name
    EXPECT_NE(text.find(name), std::string::npos) << name << "\n" << text;
  }
  const std::string file = root + "/metrics.txt";
  std::ofstream(file) << text;
  std::string cmd =
      "promtool check metrics < " + file + " > " + root + "/promtool.log 2>&1";
  int rc = std::system(cmd.c_str());
  std::ifstream log(root + "/promtool.log");
  std::string out((std::istreambuf_iterator<char>(log)), {});
  EXPECT_EQ(rc, 0) << out;
  fs::remove_all(root);
}

}  // namespace
}  // namespace mg::testing
