// mg_job_loss exists only while jobs run, so the live /metrics test never
// sees its labels; this drives the server's metrics as a running job does
// and puts the result through the same live check.
#include <gtest/gtest.h>

#include <string>

#include "server/metrics/service_metrics.h"
#include "tests/deploy/deploy_test_util.h"

namespace mg::deploy_test {
namespace {

CommandResult CheckLive(const std::string& exposition) {
  TempDir dir;
  const std::string file = dir.path() + "/metrics.txt";
  WriteFile(file, exposition);
  return Check("live", {file});
}

TEST(JobLossMetric, RunningJobsSeriesHaveTheContractsLabels) {
  server::ServiceMetrics metrics("test");
  metrics.SetJobLoss("0123456789abcdef", "total", 0.25);
  const std::string text = metrics.Exposition();
  EXPECT_NE(
      text.find("mg_job_loss{job_id=\"0123456789abcdef\",term=\"total\"} 0.25"),
      std::string::npos)
      << text;
  const CommandResult live = CheckLive(text);
  EXPECT_EQ(live.exit_code, 0) << live.output;

  metrics.ClearJobLoss("0123456789abcdef");
  EXPECT_EQ(metrics.Exposition().find("0123456789abcdef"),
            std::string::npos);
}

// A "job" label would reach Prometheus as exported_job: the check rejects it.
TEST(JobLossMetric, LiveCheckRejectsAJobLabel) {
  server::ServiceMetrics metrics("test");
  const CommandResult live =
      CheckLive(metrics.Exposition() +
                "mg_job_loss{job=\"x\",term=\"total\"} 1\n");
  EXPECT_EQ(live.exit_code, 1) << live.output;
  EXPECT_NE(live.output.find("mg_job_loss has labels ['job', 'term']"),
            std::string::npos)
      << live.output;
}

}  // namespace
}  // namespace mg::deploy_test
