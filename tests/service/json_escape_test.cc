// Log strings escaped for JSON stay valid UTF-8 whatever bytes a client
// sent; the failure kind of a job maps to its JobErrorCode.
#include "server/util/json_escape.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "server/jobs/job_error_code.h"

namespace mg::server {
namespace {

std::string RoundTrip(const std::string& bytes) {
  // nlohmann::json throws on invalid UTF-8 and unescaped control bytes.
  return nlohmann::json::parse("\"" + JsonEscaped(bytes) + "\"")
      .get<std::string>();
}

TEST(JsonEscape, ValidTextPassesUnchanged) {
  const std::string text = "caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80 plain";
  EXPECT_EQ(JsonEscaped(text), text);
  EXPECT_EQ(RoundTrip("a\"b\\c"), "a\"b\\c");
}

TEST(JsonEscape, ControlCharactersAreEscaped) {
  EXPECT_EQ(JsonEscaped(std::string("a\nb\x01\x7f\t", 6)),
            "a\\nb\\u0001\\u007f\\t");
  EXPECT_EQ(RoundTrip(std::string("\0x", 2)), std::string("\0x", 2));
}

TEST(JsonEscape, InvalidUtf8BecomesReplacementCharacters) {
  const std::string replacement = "\xEF\xBF\xBD";
  EXPECT_EQ(RoundTrip("a\xFF"
                      "b"),
            "a" + replacement + "b");
  EXPECT_EQ(RoundTrip("\xC0\xAF"), replacement + replacement);  // overlong
  EXPECT_EQ(RoundTrip("\xED\xA0\x80"),  // a UTF-16 surrogate
            replacement + replacement + replacement);
  EXPECT_EQ(RoundTrip("\xF4\x90\x80\x80"),
            replacement + replacement + replacement + replacement);
  EXPECT_EQ(RoundTrip("ok\xE2\x82"), "ok" + replacement + replacement);
  EXPECT_EQ(RoundTrip("\x80"), replacement);  // lone continuation byte
}

TEST(JobErrorCode, FailuresMapToTheirKind) {
  EXPECT_EQ(JobErrorCodeFor(InvalidArgumentError("bad"), "register", false),
            pb::JOB_ERROR_REGISTRATION);
  EXPECT_EQ(JobErrorCodeFor(InvalidArgumentError("bad"), "decode", false),
            pb::JOB_ERROR_INVALID_INPUT);
  EXPECT_EQ(JobErrorCodeFor(ResourceExhaustedError("oom"), "optimise", false),
            pb::JOB_ERROR_RESOURCE_EXHAUSTED);
  EXPECT_EQ(JobErrorCodeFor(AbortedError("non-finite"), "optimise", false),
            pb::JOB_ERROR_NUMERICAL);
  EXPECT_EQ(JobErrorCodeFor(FailedPreconditionError("no model"), "", true),
            pb::JOB_ERROR_MODEL_UNAVAILABLE);
  EXPECT_EQ(JobErrorCodeFor(InternalError("bug"), "optimise", false),
            pb::JOB_ERROR_INTERNAL);
}

}  // namespace
}  // namespace mg::server
