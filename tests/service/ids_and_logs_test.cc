// Ids and logs (issue 25): new job ids are 128 random bits, malformed ids
// are refused before any look-up on every RPC that takes one, a client's
// text cannot forge or flood a log line, and failed authentications are
// counted in full but logged within a budget.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <thread>

#include "server/jobs/job_id.h"
#include "server/util/log_budget.h"
#include "tests/service/harness.h"
#include "tests/service/metrics_scrape.h"
#include "tests/service/reason_matcher.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr char kToken[] = "ids-token";

bool IsLowerHex(const std::string& s) {
  return s.find_first_not_of("0123456789abcdef") == std::string::npos;
}

TEST(JobId, NewIdsAre128RandomBitsInHex) {
  std::set<std::string> seen;
  for (int i = 0; i < 2000; ++i) {
    const std::string id = server::NewJobId();
    ASSERT_EQ(id.size(), 32u) << id;
    ASSERT_TRUE(IsLowerHex(id)) << id;
    EXPECT_TRUE(server::CheckJobId(id).ok()) << id;
    seen.insert(id);
  }
  EXPECT_EQ(seen.size(), 2000u);
  // Every digit position takes many values: not a counter or a short seed.
  std::set<char> last_digits, first_digits;
  for (const std::string& id : seen) {
    first_digits.insert(id.front());
    last_digits.insert(id.back());
  }
  EXPECT_EQ(first_digits.size(), 16u);
  EXPECT_EQ(last_digits.size(), 16u);
}

TEST(JobId, MalformedIdsAreRefusedAndLegacyIdsAccepted) {
  EXPECT_TRUE(server::CheckJobId("0123456789abcdef").ok());  // before issue 25
  const std::string too_long(4 << 20, 'a');
  for (const std::string& bad :
       {std::string(), std::string("0123456789abcde"),
        std::string("0123456789ABCDEF"), std::string(31, 'a'),
        std::string(33, 'a'), std::string("0123456789abcdef\n"),
        std::string("../../etc/passwd"), too_long}) {
    const Status s = server::CheckJobId(bad);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << bad.substr(0, 40);
    EXPECT_THAT(s, HasReason("MALFORMED_JOB_ID"));
    const std::string message = server::HumanMessage(s);
    EXPECT_LT(message.size(), 300u);
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
  EXPECT_THAT(server::HumanMessage(server::CheckJobId(too_long)),
              HasSubstr(std::to_string(too_long.size()) + " bytes"));
}

TEST(LogBudget, OneLinePerWindowAndCountsTheRest) {
  using Clock = server::LogBudget::Clock;
  server::LogBudget budget(std::chrono::seconds(10));
  const Clock::time_point t0 = Clock::now();
  int64_t skipped = -1;
  EXPECT_TRUE(budget.Take(t0, &skipped));
  EXPECT_EQ(skipped, 0);
  for (int i = 1; i <= 5; ++i) {
    EXPECT_FALSE(budget.Take(t0 + std::chrono::seconds(i), &skipped));
  }
  EXPECT_TRUE(budget.Take(t0 + std::chrono::seconds(11), &skipped));
  EXPECT_EQ(skipped, 5);
  EXPECT_FALSE(budget.Take(t0 + std::chrono::seconds(12), &skipped));
}

class IdsAndLogs : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = MakeTempDir("mg-ids-");
    std::ofstream(root_ + "/tokens") << std::string(kToken) + " alice\n";
    server_ =
        new ServerProcess(root_ + "/data", {"--tokens", root_ + "/tokens"});
    ASSERT_TRUE(server_->Start()) << server_->log_path();
  }
  static void TearDownTestSuite() {
    delete server_;
    RemoveTree(root_);
  }
  static std::string Log() {
    std::ifstream in(server_->log_path());
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }
  static inline std::string root_;
  static inline ServerProcess* server_ = nullptr;
};

// Each RPC that takes a job id, called with `id`.
std::vector<std::pair<std::string, grpc::Status>> CallEveryIdRpc(
    pb::MaterialGan::Stub* stub, const std::string& id) {
  std::vector<std::pair<std::string, grpc::Status>> out;
  pb::Job job;
  {
    auto ctx = Context(kToken);
    pb::GetJobRequest r;
    r.set_id(id);
    out.emplace_back("GetJob", stub->GetJob(ctx.get(), r, &job));
  }
  {
    auto ctx = Context(kToken);
    pb::WatchJobRequest r;
    r.set_id(id);
    auto reader = stub->WatchJob(ctx.get(), r);
    pb::JobEvent e;
    while (reader->Read(&e)) {
    }
    out.emplace_back("WatchJob", reader->Finish());
  }
  {
    auto ctx = Context(kToken);
    pb::CancelJobRequest r;
    r.set_id(id);
    out.emplace_back("CancelJob", stub->CancelJob(ctx.get(), r, &job));
  }
  {
    auto ctx = Context(kToken);
    pb::DownloadResultsRequest r;
    r.set_id(id);
    auto reader = stub->DownloadResults(ctx.get(), r);
    pb::FileChunk c;
    while (reader->Read(&c)) {
    }
    out.emplace_back("DownloadResults", reader->Finish());
  }
  {
    auto ctx = Context(kToken);
    pb::DeleteJobRequest r;
    r.set_id(id);
    pb::DeleteJobResponse resp;
    out.emplace_back("DeleteJob", stub->DeleteJob(ctx.get(), r, &resp));
  }
  return out;
}

TEST_F(IdsAndLogs, NewlineAndHugeIdsAreRefusedAndCannotForgeLogLines) {
  auto stub = server_->Stub();
  const std::string forged = "FORGED-LINE error everything is on fire";
  const std::string newline_id = "0123456789abcdef\n" + forged;
  const std::string huge_id(4 << 20, 'f');
  for (const std::string& id : {newline_id, huge_id}) {
    for (const auto& [rpc, s] : CallEveryIdRpc(stub.get(), id)) {
      SCOPED_TRACE(rpc);
      EXPECT_THAT(
          s, IsRefusal(grpc::StatusCode::INVALID_ARGUMENT, "MALFORMED_JOB_ID"));
      EXPECT_LT(s.error_message().size(), 300u);
    }
  }
  // Well-formed ids of both lengths reach the look-up.
  for (const std::string& id : {std::string(16, '0'), std::string(32, '0')}) {
    for (const auto& [rpc, s] : CallEveryIdRpc(stub.get(), id)) {
      SCOPED_TRACE(rpc + " " + id);
      EXPECT_THAT(s, IsRefusal(grpc::StatusCode::NOT_FOUND, "NOT_FOUND"));
    }
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const std::string log = Log();
  std::istringstream lines(log);
  int refusals = 0;
  for (std::string line; std::getline(lines, line);) {
    EXPECT_NE(line.rfind(forged, 0), 0u) << "a forged line: " << line;
    EXPECT_LT(line.size(), 16384u) << line.substr(0, 200);
    if (line.find("MALFORMED_JOB_ID") != std::string::npos) ++refusals;
  }
  EXPECT_EQ(refusals, 10) << log.substr(0, 4000);
  EXPECT_THAT(log, HasSubstr("FORGED-LINE"));  // quoted, escaped
  EXPECT_LT(log.size(), size_t{1} << 20);      // the 4 MiB id never echoed
}

// Text a log message quotes verbatim (here a --tokens path the server
// cannot read) stays on its line, and a long one is cut.
TEST(TextLog, MessagesAreEscapedAndCut) {
  const std::string root = MakeTempDir("mg-textlog-");
  const std::string forged = "FORGED-LINE critical all tokens leaked";
  ServerProcess forging(root + "/data", {"--tokens", root + "/t\n" + forged});
  EXPECT_FALSE(forging.Start());
  ServerProcess long_path(
      root + "/data2",
      {"--tokens", root + "/" + std::string(9000, 'p') + "\n" + forged});
  EXPECT_FALSE(long_path.Start());
  for (const ServerProcess* server : {&forging, &long_path}) {
    std::ifstream in(server->log_path());
    bool named = false;
    for (std::string line; std::getline(in, line);) {
      EXPECT_NE(line.rfind(forged, 0), 0u) << "a forged line: " << line;
      EXPECT_LT(line.size(), 4096u + 512u) << line.substr(0, 200);
      if (line.find("tokens file") != std::string::npos) named = true;
    }
    EXPECT_TRUE(named) << server->log_path();
  }
  std::ifstream in(long_path.log_path());
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_THAT(text.str(), HasSubstr("bytes cut]"));
  RemoveTree(root);
}

TEST_F(IdsAndLogs, SubmittedJobsGetNewIds) {
  WriteSyntheticCapture(root_ + "/capture", 3, 32);
  auto stub = server_->Stub();
  pb::Job job;
  ASSERT_TRUE(SubmitFiles(
                  stub.get(),
                  [] {
                    pb::SubmitHeader h;
                    *h.mutable_options() = PerPixel(2, 32);
                    return h;
                  }(),
                  ReadFolder(root_ + "/capture"), &job, kToken)
                  .ok());
  EXPECT_EQ(job.id().size(), 32u) << job.id();
  EXPECT_TRUE(IsLowerHex(job.id())) << job.id();
  EXPECT_TRUE(
      WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 120, nullptr, kToken));
}

TEST_F(IdsAndLogs, FailedAuthenticationsAreCountedAndLoggedWithinABudget) {
  const auto count_lines = [] {
    std::istringstream lines(Log());
    int n = 0;
    for (std::string line; std::getline(lines, line);) {
      if (line.find("unknown token") != std::string::npos) ++n;
    }
    return n;
  };
  const double before = MetricSample(ScrapeMetrics(server_->metrics_port()),
                                     "mg_auth_failures_total");
  ASSERT_GE(before, 0);
  const int lines_before = count_lines();
  auto stub = server_->Stub();
  constexpr int kTries = 300;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kTries; ++i) {
    auto ctx = Context("wrong-token-" + std::to_string(i));
    pb::GetJobRequest r;
    r.set_id(std::string(32, '0'));
    pb::Job job;
    ASSERT_EQ(stub->GetJob(ctx.get(), r, &job).error_code(),
              grpc::StatusCode::UNAUTHENTICATED);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(MetricSample(ScrapeMetrics(server_->metrics_port()),
                         "mg_auth_failures_total"),
            before + kTries);
  // One line per 10 s window at most (server/api/service_impl.cc).
  const int logged = count_lines() - lines_before;
  EXPECT_GE(logged, 1);
  EXPECT_LE(logged, 2 + static_cast<int>(seconds / 10)) << seconds << " s";
}

}  // namespace
}  // namespace mg::testing
