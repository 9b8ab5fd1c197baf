// Readiness that tells the truth (issue 25, server/app/readiness.h): the
// API service's health status and /readyz fail while the job store does not
// answer or a running job sends no progress, and recover after; liveness
// (/healthz, the health of service "") stays up throughout.
#include "server/app/readiness.h"

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <httplib.h>

#include <chrono>
#include <functional>
#include <thread>
#include <vector>

#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/service/harness.h"
#include "tests/service/postgres_server.h"

namespace mg::testing {
namespace {

using server::Readiness;
using Health = grpc::health::v1::HealthCheckResponse;

constexpr char kApi[] = "materialgan.v1.MaterialGan";

TEST(ReadinessMonitor, FollowsTheStoreAndTheQuietestJob) {
  Status store = OkStatus();
  double quiet = 0;
  std::vector<std::string> changes;
  Readiness readiness({[&] { return store; }, [&] { return quiet; }},
                      /*stall_seconds=*/10, /*period_seconds=*/0,
                      [&](const std::string& why) { changes.push_back(why); });
  readiness.Check();
  EXPECT_EQ(readiness.reason(), "");
  EXPECT_TRUE(changes.empty());  // it starts ready

  store = Status(StatusCode::kUnavailable, "connection refused");
  readiness.Check();
  readiness.Check();
  ASSERT_EQ(changes.size(), 1u);  // one report per change
  EXPECT_NE(changes[0].find("job store does not answer: connection refused"),
            std::string::npos)
      << changes[0];

  store = OkStatus();
  quiet = 10;  // at the bound: still ready
  readiness.Check();
  ASSERT_EQ(changes.size(), 2u);
  EXPECT_EQ(changes[1], "");

  quiet = 11;
  readiness.Check();
  quiet = 12;
  readiness.Check();
  ASSERT_EQ(changes.size(), 3u);
  EXPECT_NE(changes[2].find("no progress for 11 s"), std::string::npos)
      << changes[2];
  EXPECT_NE(readiness.reason().find("for 12 s"), std::string::npos)
      << "the reason's figure stays current: " << readiness.reason();

  quiet = 0;
  readiness.Check();
  ASSERT_EQ(changes.size(), 4u);
  EXPECT_EQ(readiness.reason(), "");
}

// The health status of `service` and /readyz, as a load balancer sees them.
class Probe {
 public:
  explicit Probe(const ServerProcess& server)
      : health_(grpc::health::v1::Health::NewStub(grpc::CreateChannel(
            server.address(), grpc::InsecureChannelCredentials()))),
        http_("127.0.0.1", server.metrics_port()) {}

  Health::ServingStatus Status(const std::string& service) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::seconds(5));
    grpc::health::v1::HealthCheckRequest req;
    req.set_service(service);
    Health resp;
    if (!health_->Check(&ctx, req, &resp).ok()) return Health::UNKNOWN;
    return resp.status();
  }
  // /readyz's status code and body; 0 when it does not answer.
  std::pair<int, std::string> Ready(const char* path = "/readyz") {
    auto res = http_.Get(path);
    if (!res) return {0, ""};
    return {res->status, res->body};
  }
  // Polls until the API's health is `want` (checked every 100 ms).
  bool WaitFor(Health::ServingStatus want, double seconds) {
    const auto give_up = std::chrono::steady_clock::now() +
                         std::chrono::duration<double>(seconds);
    while (Status(kApi) != want) {
      if (std::chrono::steady_clock::now() > give_up) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return true;
  }

 private:
  std::unique_ptr<grpc::health::v1::Health::Stub> health_;
  httplib::Client http_;
};

// The monitor probes every second: a change shows within a few seconds on
// an idle machine; the 60 s caps only bound a loaded one.
constexpr double kChangeSeconds = 60;

TEST(Readiness, AStoppedDatabaseTakesTheServerOutOfServiceUntilItIsBack) {
  std::unique_ptr<PostgresServer> pg;
  MG_REQUIRE_POSTGRES(pg);
  const std::string root = MakeTempDir("mg-ready-");
  ServerProcess server(root + "/data", {"--store", pg->NewDatabase()});
  ASSERT_TRUE(server.Start()) << server.log_path();
  Probe probe(server);
  EXPECT_EQ(probe.Status(kApi), Health::SERVING);
  EXPECT_EQ(probe.Ready().first, 200);

  ASSERT_TRUE(pg->Stop());
  EXPECT_TRUE(probe.WaitFor(Health::NOT_SERVING, kChangeSeconds));
  auto [code, body] = probe.Ready();
  EXPECT_EQ(code, 503);
  EXPECT_NE(body.find("job store does not answer"), std::string::npos) << body;
  // Liveness stays simple: the process is up, a restart would not help.
  EXPECT_EQ(probe.Status(""), Health::SERVING);
  EXPECT_EQ(probe.Ready("/healthz").first, 200);

  ASSERT_TRUE(pg->StartAgain());
  EXPECT_TRUE(probe.WaitFor(Health::SERVING, kChangeSeconds));
  EXPECT_EQ(probe.Ready().first, 200);
  EXPECT_NE(Slurp(server.log_path()).find("not ready: the job store"),
            std::string::npos);
  server.Terminate();
  RemoveTree(root);
}

TEST(Readiness, AWedgedWorkerTakesTheServerOutOfServiceUntilItsJobEnds) {
  const std::string root = MakeTempDir("mg-ready-");
  WriteSyntheticCapture(root + "/capture", 3, 16);
  ScopedFault stall("stall");  // the job waits after decoding, no progress
  ServerProcess server(root + "/data", {"--readiness-stall-seconds", "2"});
  ASSERT_TRUE(server.Start()) << server.log_path();
  Probe probe(server);
  auto stub = server.Stub();
  pb::Job job;
  ASSERT_TRUE(
      SubmitCapture(stub.get(), root + "/capture", PerPixel(5, 16), &job).ok());
  ASSERT_TRUE(WaitForState(stub.get(), job.id(), pb::RUNNING, 30));

  EXPECT_TRUE(probe.WaitFor(Health::NOT_SERVING, kChangeSeconds));
  auto [code, body] = probe.Ready();
  EXPECT_EQ(code, 503);
  EXPECT_NE(body.find("a running job has made no progress for"),
            std::string::npos)
      << body;
  EXPECT_EQ(probe.Status(""), Health::SERVING);

  auto ctx = Context();
  pb::CancelJobRequest cancel;
  cancel.set_id(job.id());
  pb::Job cancelled;
  ASSERT_TRUE(stub->CancelJob(ctx.get(), cancel, &cancelled).ok());
  EXPECT_TRUE(probe.WaitFor(Health::SERVING, kChangeSeconds));
  EXPECT_EQ(probe.Ready().first, 200);
  server.Terminate();
  RemoveTree(root);
}

}  // namespace
}  // namespace mg::testing
