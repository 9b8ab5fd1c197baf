// /metrics has every contract metric from start-up and passes
// `promtool check metrics`; /healthz and /readyz answer.
#include <gtest/gtest.h>
#include <httplib.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "tests/service/harness.h"
#include "tests/service/metrics_scrape.h"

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
  RemoveTree(root);
}

// go-grpc-prometheus' names and labels, so that stock gRPC dashboards work:
// counted by the server interceptor for every service, health included.
TEST(Metrics, GrpcServerMetricsAreGoGrpcPrometheusOnes) {
  const std::string root = MakeTempDir("mg-grpc-metrics-");
  WriteSyntheticCapture(root + "/capture", 3, 32);
  ServerProcess server(root + "/data");
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  pb::Job job;
  ASSERT_TRUE(
      SubmitCapture(stub.get(), root + "/capture", PerPixel(5, 32), &job).ok());
  int watched = 0;
  {
    auto ctx = Context();
    pb::WatchJobRequest req;
    req.set_id(job.id());
    auto reader = stub->WatchJob(ctx.get(), req);
    pb::JobEvent e;
    while (reader->Read(&e)) ++watched;
    ASSERT_TRUE(reader->Finish().ok());
  }
  {
    auto ctx = Context();
    pb::GetJobRequest missing;
    missing.set_id("0000000000000000");
    pb::Job ignored;
    ASSERT_EQ(stub->GetJob(ctx.get(), missing, &ignored).error_code(),
              grpc::StatusCode::NOT_FOUND);
  }
  const std::string text = ScrapeMetrics(server.metrics_port());
  ASSERT_FALSE(text.empty());
  const std::string service = "grpc_service=\"materialgan.v1.MaterialGan\"";
  const std::string submit =
      "grpc_method=\"SubmitJob\"," + service + ",grpc_type=\"client_stream\"";
  const std::string watch =
      "grpc_method=\"WatchJob\"," + service + ",grpc_type=\"server_stream\"";
  const std::string get =
      "grpc_method=\"GetJob\"," + service + ",grpc_type=\"unary\"";
  EXPECT_EQ(MetricSample(text, "grpc_server_started_total{" + submit + "}"), 1)
      << text;
  EXPECT_EQ(MetricSample(text, "grpc_server_handled_total{grpc_code=\"OK\"," +
                                   submit + "}"),
            1);
  // The header, then at least one chunk; the reply.
  EXPECT_GE(
      MetricSample(text, "grpc_server_msg_received_total{" + submit + "}"), 2);
  EXPECT_EQ(MetricSample(text, "grpc_server_msg_sent_total{" + submit + "}"),
            1);
  EXPECT_EQ(MetricSample(text, "grpc_server_msg_sent_total{" + watch + "}"),
            watched);
  EXPECT_EQ(MetricSample(text, "grpc_server_msg_received_total{" + watch + "}"),
            1);
  EXPECT_EQ(
      MetricSample(text, "grpc_server_handled_total{grpc_code=\"NotFound\"," +
                             get + "}"),
      1);
  EXPECT_EQ(
      MetricSample(text, "grpc_server_handling_seconds_count{" + submit + "}"),
      1);
  EXPECT_EQ(MetricSample(text, "grpc_server_handling_seconds_bucket{" + submit +
                                   ",le=\"+Inf\"}"),
            1);
  // The harness's readiness probe went through the same interceptor.
  EXPECT_NE(text.find("grpc_server_handled_total{grpc_code=\"OK\","
                      "grpc_method=\"Check\",grpc_service=\"grpc.health.v1."
                      "Health\",grpc_type=\"unary\"}"),
            std::string::npos);
  std::ofstream(root + "/metrics.txt") << text;
  EXPECT_EQ(std::system(("promtool check metrics < " + root +
                         "/metrics.txt > /dev/null 2>&1")
                            .c_str()),
            0);
  RemoveTree(root);
}

}  // namespace
}  // namespace mg::testing
