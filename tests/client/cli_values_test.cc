// mgclient's flag values (--refine lists, --token-file) and error output
// (one line for people, {"error": {...}} for scripts), without a server.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "client/error_output.h"
#include "client/flag_values.h"

namespace mg::client {
namespace {

TEST(ResolutionList, CommaListsAndTheOldSpaceSeparatedWords) {
  std::vector<int> r;
  std::string error;
  ASSERT_TRUE(ParseResolutionList({"512,1024"}, &r, &error)) << error;
  EXPECT_EQ(r, (std::vector<int>{512, 1024}));
  ASSERT_TRUE(ParseResolutionList({"512", "1024"}, &r, &error)) << error;
  EXPECT_EQ(r, (std::vector<int>{512, 1024}));
  ASSERT_TRUE(ParseResolutionList({"0"}, &r, &error)) << error;
  EXPECT_EQ(r, (std::vector<int>{0}));
  for (const char* bad : {"512,x", "-1", "512,,1024", "1e3"}) {
    EXPECT_FALSE(ParseResolutionList({bad}, &r, &error)) << bad;
    EXPECT_NE(error.find(bad), std::string::npos) << error;
  }
}

TEST(TokenFile, FirstLineWithoutSurroundingSpace) {
  const std::string path = ::testing::TempDir() + "/mg-token-file";
  std::ofstream(path) << "  alice-token \t\nignored second line\n";
  std::string token, error;
  ASSERT_TRUE(ReadTokenFile(path, &token, &error)) << error;
  EXPECT_EQ(token, "alice-token");
  std::ofstream(path) << "\n";
  EXPECT_FALSE(ReadTokenFile(path, &token, &error));
  EXPECT_NE(error.find("no token"), std::string::npos) << error;
  std::remove(path.c_str());
  EXPECT_FALSE(ReadTokenFile(path, &token, &error));
  EXPECT_NE(error.find(path), std::string::npos) << error;
}

TEST(ErrorOutput, JsonObjectAndHumanLine) {
  const ClientError e = ErrorOf(
      grpc::Status(grpc::StatusCode::NOT_FOUND, "job \"j-1\" not found"));
  const nlohmann::json j = nlohmann::json::parse(ErrorJson(e));
  EXPECT_EQ(j["error"]["code"], "NOT_FOUND");
  EXPECT_EQ(j["error"]["reason"], "");  // no ErrorInfo in this status
  EXPECT_EQ(j["error"]["message"], "job \"j-1\" not found");
  EXPECT_EQ(j.size(), 1u);
  EXPECT_EQ(j["error"].size(), 3u);
  EXPECT_EQ(ErrorLine("get j-1", e),
            "mgclient: get j-1: job \"j-1\" not found [NOT_FOUND]");
  const ClientError local =
      LocalError(grpc::StatusCode::INVALID_ARGUMENT, "bad flag");
  EXPECT_EQ(ErrorLine("", local), "mgclient: bad flag [INVALID_ARGUMENT]");
  EXPECT_EQ(ErrorLine("", {"RESOURCE_EXHAUSTED", "QUEUE_FULL", "full"}),
            "mgclient: full [RESOURCE_EXHAUSTED QUEUE_FULL]");
}

}  // namespace
}  // namespace mg::client
