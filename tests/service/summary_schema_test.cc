// The published summary schema accepts what the server sends and refuses
// what it must not: the check run on every summary the service tests
// receive (tests/service/summary_schema.h) can fail.
#include "tests/service/summary_schema.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "tests/service/harness.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TEST(SummarySchema, AcceptsTheServersSummaryAndRefusesBrokenOnes) {
  const std::string root = MakeTempDir("mg-summary-schema-");
  WriteSyntheticCapture(root + "/capture", 3, 32);
  std::string summary;
  {
    ServerProcess server(root + "/data");
    ASSERT_TRUE(server.Start()) << server.log_path();
    auto stub = server.Stub();
    pb::Job job;
    ASSERT_TRUE(
        SubmitCapture(stub.get(), root + "/capture", PerPixel(3, 32), &job)
            .ok());
    pb::Job done;
    ASSERT_TRUE(WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 60, &done));
    summary = done.summary_json();
  }
  // The harness's channel recorded it for the end-of-process check.
  const auto recorded = RecordedSummaries();
  EXPECT_NE(std::find(recorded.begin(), recorded.end(), summary),
            recorded.end());
  EXPECT_EQ(SummarySchemaViolations({summary}), "") << summary;

  const json good = json::parse(summary);
  json no_method = good, text_count = good, unknown_key = good,
       unknown_loss = good;
  no_method.erase("method");
  text_count["iterations"] = "3";
  unknown_key["surprise"] = 1;
  unknown_loss["losses"]["extra"] = 0.5;
  for (const json& bad : {no_method, text_count, unknown_key, unknown_loss}) {
    EXPECT_NE(SummarySchemaViolations({bad.dump()}), "") << bad.dump();
  }
  RemoveTree(root);
}

}  // namespace
}  // namespace mg::testing
