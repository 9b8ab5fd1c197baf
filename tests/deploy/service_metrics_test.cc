// mgserver's metrics through prometheus-cpp: the exposition passes promtool,
// keeps families without series visible, has every RPC's go-grpc-prometheus
// series from start-up, accrues worker busy time and reads the
// process_* metrics from /proc (open descriptors follow open files).
#include "server/metrics/service_metrics.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <ctime>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "tests/deploy/deploy_test_util.h"

namespace mg::deploy_test {
namespace {

double Sample(const std::string& text, const std::string& series) {
  std::smatch m;
  const std::regex re(
      "\n" + std::regex_replace(series, std::regex(R"([{}+])"), R"(\$&)") +
      " ([-+0-9.eE]+)\n");
  if (!std::regex_search(text, m, re)) return -1;
  return std::stod(m[1]);
}

TEST(ServiceMetrics, ExpositionPassesPromtool) {
  server::ServiceMetrics metrics("1.2.3", "abc");
  metrics.ObserveRpc("GetJob", "NOT_FOUND");
  metrics.SetJobLoss("0123456789abcdef", "mse", 0.5);
  TempDir dir;
  const std::string file = dir.path() + "/metrics.txt";
  WriteFile(file, metrics.Exposition());
  const CommandResult promtool =
      RunCommand({"promtool", "check", "metrics"}, file);
  EXPECT_EQ(promtool.exit_code, 0) << promtool.output;
  const CommandResult live = Check("live", {file});
  EXPECT_EQ(live.exit_code, 0) << live.output;
}

TEST(ServiceMetrics, RpcCountsAndEveryMethodFromStartUp) {
  server::ServiceMetrics metrics("1.2.3");
  metrics.ObserveRpc("GetJob", "NOT_FOUND");
  metrics.ObserveRpc("GetJob", "NOT_FOUND");
  const std::string text = metrics.Exposition();
  EXPECT_EQ(Sample(text,
                   "mg_grpc_requests_total{code=\"NOT_FOUND\","
                   "method=\"GetJob\"}"),
            2);
  // Every method of the service is there from start-up, at zero, with the
  // go-grpc-prometheus labels (the live values: tests/service/metrics_test.cc).
  const std::string service = "grpc_service=\"materialgan.v1.MaterialGan\"";
  EXPECT_EQ(Sample(text,
                   "grpc_server_handling_seconds_count{grpc_method=\""
                   "GetServerInfo\"," +
                       service + ",grpc_type=\"unary\"}"),
            0);
  EXPECT_EQ(
      Sample(text, "grpc_server_started_total{grpc_method=\"SubmitJob\"," +
                       service + ",grpc_type=\"client_stream\"}"),
      0);
  EXPECT_EQ(Sample(text,
                   "grpc_server_handled_total{grpc_code=\"OK\","
                   "grpc_method=\"WatchJob\"," +
                       service + ",grpc_type=\"server_stream\"}"),
            0);
  EXPECT_EQ(Sample(text,
                   "grpc_server_msg_sent_total{grpc_method=\""
                   "DownloadResults\"," +
                       service + ",grpc_type=\"server_stream\"}"),
            0);
  EXPECT_EQ(
      Sample(text, "mg_build_info{model_hash=\"none\",version=\"1.2.3\"}"), 1);
}

TEST(ServiceMetrics, JobLossFamilyStaysVisibleWithoutSeries) {
  server::ServiceMetrics metrics("1");
  metrics.SetJobLoss("00000000000000aa", "total", 1);
  metrics.ClearJobLoss("00000000000000aa");
  const std::string text = metrics.Exposition();
  EXPECT_NE(text.find("# TYPE mg_job_loss gauge\n"), std::string::npos);
  EXPECT_EQ(text.find("00000000000000aa"), std::string::npos) << text;
}

TEST(ServiceMetrics, WorkerBusyTimeAccruesWhileAJobRuns) {
  server::ServiceMetrics metrics("1");
  EXPECT_EQ(Sample(metrics.Exposition(), "mg_worker_busy_seconds_total"), 0);
  metrics.WorkerStarted();
  std::this_thread::sleep_for(std::chrono::milliseconds(120));
  const std::string running = metrics.Exposition();
  EXPECT_EQ(Sample(running, "mg_workers_busy"), 1);
  EXPECT_GE(Sample(running, "mg_worker_busy_seconds_total"), 0.1);
  metrics.WorkerFinished();
  const double done =
      Sample(metrics.Exposition(), "mg_worker_busy_seconds_total");
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  // Idle: no more busy time.
  EXPECT_NEAR(Sample(metrics.Exposition(), "mg_worker_busy_seconds_total"),
              done, 1e-3);
}

TEST(ServiceMetrics, ProcessMetricsComeFromProc) {
  server::ServiceMetrics metrics("1");
  const std::string before = metrics.Exposition();
  const double fds = Sample(before, "process_open_fds");
  ASSERT_GE(fds, 3);  // stdin, stdout, stderr at least
  std::vector<int> opened;
  for (int i = 0; i < 5; ++i) opened.push_back(open("/dev/null", O_RDONLY));
  const std::string after = metrics.Exposition();
  EXPECT_EQ(Sample(after, "process_open_fds"), fds + 5);
  for (int fd : opened) close(fd);
  EXPECT_GT(Sample(after, "process_resident_memory_bytes"), 1 << 20);
  EXPECT_GE(Sample(after, "process_virtual_memory_bytes"),
            Sample(after, "process_resident_memory_bytes"));
  EXPECT_GE(Sample(after, "process_max_fds"), fds + 5);
  // Burn CPU for 50 ms: the counter must move by about that much.
  const double cpu = Sample(after, "process_cpu_seconds_total");
  const std::clock_t start_clock = std::clock();
  volatile double sink = 0;
  while (std::clock() - start_clock < CLOCKS_PER_SEC / 20) sink = sink + 1;
  EXPECT_GE(Sample(metrics.Exposition(), "process_cpu_seconds_total"),
            cpu + 0.03);
  const double start = Sample(after, "process_start_time_seconds");
  const double now = static_cast<double>(time(nullptr));
  EXPECT_LE(start, now + 1);
  EXPECT_GT(start, now - 24 * 3600);  // this test process started today
}

}  // namespace
}  // namespace mg::deploy_test
