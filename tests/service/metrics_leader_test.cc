// Scale-out metrics: replicas on one PostgreSQL store export the cluster's
// job gauges from one replica only (the holder of the metrics leader lock),
// so that a sum over replicas counts each job once; when the leader dies,
// another replica takes over.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "tests/service/harness.h"
#include "tests/service/metrics_scrape.h"
#include "tests/service/postgres_server.h"

namespace mg::testing {
namespace {

double Sample(const ServerProcess& server, const std::string& series) {
  return MetricSample(ScrapeMetrics(server.metrics_port()), series);
}

constexpr char kLeader[] = "mg_metrics_leader";
constexpr char kSucceeded[] = "mg_jobs{state=\"succeeded\"}";

TEST(MetricsLeader, OneReplicaExportsTheClusterGauges) {
  std::unique_ptr<PostgresServer> pg;
  MG_REQUIRE_POSTGRES(pg);
  const std::string url = pg->NewDatabase();
  const std::string root = MakeTempDir("mg-leader-");
  WriteSyntheticCapture(root + "/capture", 3, 32);
  std::vector<std::unique_ptr<ServerProcess>> replicas;
  for (const char* name : {"a", "b"}) {
    replicas.push_back(std::make_unique<ServerProcess>(
        root + "/data",
        std::vector<std::string>{"--store", url, "--replica", name,
                                 "--lease-seconds", "2", "--workers", "1"},
        root + "/" + name + ".log"));
    ASSERT_TRUE(replicas.back()->Start()) << replicas.back()->log_path();
  }
  auto stub = replicas[0]->Stub();
  for (int seed : {1, 2}) {
    pb::JobOptions options = PerPixel(3, 32);
    options.set_seed(seed);
    pb::Job job;
    ASSERT_TRUE(
        SubmitCapture(stub.get(), root + "/capture", options, &job).ok());
    ASSERT_TRUE(WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 60));
  }
  // Idle workers refresh the gauges every few seconds.
  auto settled = [&](const std::vector<ServerProcess*>& alive) {
    for (int i = 0; i < 100; ++i) {
      double leaders = 0, succeeded = 0;
      for (const ServerProcess* r : alive) {
        leaders += Sample(*r, kLeader);
        succeeded += Sample(*r, kSucceeded);
      }
      if (leaders == 1 && succeeded == 2) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    return false;
  };
  ASSERT_TRUE(settled({replicas[0].get(), replicas[1].get()}))
      << "leaders " << Sample(*replicas[0], kLeader) << " + "
      << Sample(*replicas[1], kLeader) << ", succeeded "
      << Sample(*replicas[0], kSucceeded) << " + "
      << Sample(*replicas[1], kSucceeded);
  const int leader = Sample(*replicas[0], kLeader) == 1 ? 0 : 1;
  EXPECT_EQ(Sample(*replicas[1 - leader], kSucceeded), 0);
  replicas[leader]->Kill9();
  ServerProcess* survivor = replicas[1 - leader].get();
  EXPECT_TRUE(settled({survivor}))
      << "the survivor did not take over: leader " << Sample(*survivor, kLeader)
      << ", succeeded " << Sample(*survivor, kSucceeded);
  replicas.clear();
  RemoveTree(root);
}

}  // namespace
}  // namespace mg::testing
