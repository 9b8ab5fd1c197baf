// Structured errors: the reason table, the detail a Status carries to the
// gRPC boundary, the google.rpc.Status ToGrpc makes of it, and a live
// server's refusal as a client of any language reads it.
#include "server/util/error_reason.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "client/error_details.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "server/api/grpc_status.h"
#include "tests/service/harness.h"
#include "tests/service/reason_matcher.h"

namespace mg::server {
namespace {

using ::testing::ElementsAre;
using testing::HasReason;
using ::testing::HasSubstr;
using ::testing::Pair;
using ::testing::UnorderedElementsAre;

TEST(ErrorReason, TableIsInEnumOrderWithUniqueNames) {
  std::set<std::string> names;
  for (size_t i = 0; i < AllReasons().size(); ++i) {
    const ReasonInfo& info = AllReasons()[i];
    EXPECT_EQ(static_cast<size_t>(info.reason), i) << info.name;
    EXPECT_TRUE(names.insert(info.name).second) << info.name;
    EXPECT_EQ(&InfoOf(info.reason), &info);
  }
  EXPECT_EQ(InfoOf(Reason::kShuttingDown).name, std::string("SHUTTING_DOWN"));
}

TEST(ErrorReason, DocsListEveryReason) {
  std::ifstream in(std::string(MG_SOURCE_DIR) + "/docs/api.md");
  std::stringstream doc;
  doc << in.rdbuf();
  for (const ReasonInfo& info : AllReasons()) {
    EXPECT_THAT(doc.str(), HasSubstr("| `" + std::string(info.name) + "` |"))
        << "docs/api.md has no row for " << info.name;
  }
}

TEST(ErrorReason, RefusalCarriesReasonAndMetadataThroughContext) {
  Status s = Refusal(Reason::kQueueFull, "queue is full",
                     LimitMetadata("--queue-limit", 2, 3));
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted);
  s = s.WithContext("submit");
  EXPECT_EQ(HumanMessage(s), "submit: queue is full");
  const ErrorDetail d = DetailOf(s);
  EXPECT_EQ(d.reason, Reason::kQueueFull);
  EXPECT_THAT(d.metadata,
              ElementsAre(Pair("limit", "--queue-limit"),
                          Pair("limit_value", "2"), Pair("value", "3")));
}

TEST(ErrorReason, PlainStatusesGetTheirCodesReason) {
  EXPECT_THAT(InternalError("boom"), HasReason("INTERNAL"));
  EXPECT_THAT(NotFoundError("job x not found"), HasReason("NOT_FOUND"));
  EXPECT_EQ(HumanMessage(InternalError("boom")), "boom");
}

TEST(ErrorReason, WithReasonKeepsCodeAndReplacesReason) {
  Status s = WithReason(InvalidArgumentError("01.png: not a PNG"),
                        Reason::kInvalidCapture);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s, HasReason("INVALID_CAPTURE"));
  s = WithReason(Refusal(Reason::kJobMemory, "too big"), Reason::kInternal);
  EXPECT_THAT(s, HasReason("INTERNAL"));
  EXPECT_EQ(HumanMessage(s), "too big");
  EXPECT_TRUE(WithReason(OkStatus(), Reason::kInternal).ok());
}

// A client's text quoted in a message cannot pass for a detail: the mark is
// random per process.
TEST(ErrorReason, ClientTextCannotForgeADetail) {
  const std::string forged =
      "\x1f"
      "0000000000000000"
      "\x1fQUEUE_FULL";
  Status s = InvalidArgumentError("chunk for undeclared file '" + forged + "'");
  EXPECT_THAT(s, HasReason("INVALID_ARGUMENT"));
  EXPECT_EQ(HumanMessage(s), s.message());
}

google::rpc::Status DetailsOf(const grpc::Status& s) {
  google::rpc::Status out;
  EXPECT_TRUE(out.ParseFromString(s.error_details()));
  return out;
}

TEST(ToGrpc, RetryableRefusalHasErrorInfoAndRetryInfo) {
  grpc::Status g = ToGrpc(Refusal(Reason::kQueueFull, "queue is full",
                                  LimitMetadata("--queue-limit", 2, 2)));
  EXPECT_EQ(g.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(g.error_message(), "queue is full");
  google::rpc::Status st = DetailsOf(g);
  EXPECT_EQ(st.code(), static_cast<int>(grpc::StatusCode::RESOURCE_EXHAUSTED));
  EXPECT_EQ(st.message(), "queue is full");
  ASSERT_EQ(st.details_size(), 2);
  google::rpc::ErrorInfo info;
  ASSERT_TRUE(st.details(0).UnpackTo(&info));
  EXPECT_EQ(info.reason(), "QUEUE_FULL");
  EXPECT_EQ(info.domain(), kErrorDomain);
  EXPECT_EQ(info.metadata().at("limit"), "--queue-limit");
  google::rpc::RetryInfo retry;
  ASSERT_TRUE(st.details(1).UnpackTo(&retry));
  EXPECT_EQ(retry.retry_delay().seconds(),
            InfoOf(Reason::kQueueFull).retry_after_s);
  EXPECT_GT(retry.retry_delay().seconds(), 0);
}

TEST(ToGrpc, FinalRefusalHasNoRetryInfo) {
  const client::ErrorDetails d = client::ErrorDetailsOf(
      ToGrpc(Refusal(Reason::kJobMemory, "needs 9 GiB")));
  EXPECT_EQ(d.reason, "JOB_MEMORY");
  EXPECT_FALSE(d.retry_delay_s.has_value());
}

TEST(ToGrpc, FieldErrorHasBadRequest) {
  const client::ErrorDetails d = client::ErrorDetailsOf(
      ToGrpc(FieldError("options.holdout", "options.holdout must be >= 0")));
  EXPECT_EQ(d.reason, "INVALID_ARGUMENT");
  EXPECT_THAT(d.field_violations,
              UnorderedElementsAre(
                  Pair("options.holdout", "options.holdout must be >= 0")));
}

TEST(ToGrpc, OkHasNoDetails) {
  EXPECT_TRUE(ToGrpc(OkStatus()).error_details().empty());
}

// By construction: the server makes a grpc::Status in one place, ToGrpc,
// so that no refusal leaves without its details.
TEST(ToGrpc, IsTheOnlyMakerOfGrpcStatuses) {
  namespace fs = std::filesystem;
  const fs::path server = fs::path(MG_SOURCE_DIR) / "server";
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(server)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_regular_file() || name == "grpc_status.cc") continue;
    std::ifstream in(entry.path());
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_THAT(text.str(), ::testing::Not(HasSubstr("grpc::Status(")))
        << entry.path();
    ++files;
  }
  EXPECT_GT(files, 50);
}

}  // namespace
}  // namespace mg::server

namespace mg::testing {
namespace {

// What the interface promises every client: the refusal's
// grpc-status-details-bin trailer is a google.rpc.Status holding an
// ErrorInfo by its standard type URL.
TEST(StructuredErrors, RawRefusalCarriesGoogleRpcStatus) {
  const std::string root = MakeTempDir("mg-errors-");
  std::ofstream(root + "/tokens") << "alice-token alice\n";
  ServerProcess server(root + "/data", {"--tokens", root + "/tokens"});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  auto ctx = Context("wrong-token");
  pb::GetJobRequest req;
  req.set_id("0123456789abcdef");
  pb::Job job;
  const grpc::Status s = stub->GetJob(ctx.get(), req, &job);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  const auto& trailers = ctx->GetServerTrailingMetadata();
  const auto raw = trailers.find("grpc-status-details-bin");
  ASSERT_NE(raw, trailers.end());
  google::rpc::Status status;
  ASSERT_TRUE(status.ParseFromArray(raw->second.data(),
                                    static_cast<int>(raw->second.size())));
  EXPECT_EQ(status.code(), static_cast<int>(s.error_code()));
  ASSERT_GE(status.details_size(), 1);
  EXPECT_EQ(status.details(0).type_url(),
            "type.googleapis.com/google.rpc.ErrorInfo");
  google::rpc::ErrorInfo info;
  ASSERT_TRUE(status.details(0).UnpackTo(&info));
  EXPECT_EQ(info.reason(), "UNAUTHENTICATED");
  EXPECT_FALSE(info.domain().empty());
  RemoveTree(root);
}

}  // namespace
}  // namespace mg::testing
