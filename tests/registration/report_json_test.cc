// report.json read back (core/io/registration/report_json.h): what the
// writer produces parses to the same entries; malformed reports are
// refused naming the entry and field, never thrown or half-read.
#include "core/io/registration/report_json.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace mg {
namespace {

namespace fs = std::filesystem;

RegistrationResult TwoUsedOneDropped() {
  RegistrationResult result;
  PhotoReport a;
  a.file = "/photos/IMG_1.jpg";
  a.used = true;
  a.index = 1;
  a.tags_found = 16;
  a.reprojection_px = 0.4;
  a.posed = true;
  a.camera_distance_cm = 31.5;
  a.camera_x_cm = 1, a.camera_y_cm = -2, a.camera_z_cm = 30;
  a.highlight_u = 0.45, a.highlight_v = 0.55;
  a.blur_px = 0.7;
  PhotoReport b;
  b.file = "/photos/IMG_2.jpg";
  b.reason = "tags missing: 3 of 16 frame tags found, 12 needed";
  b.tags_found = 3;
  PhotoReport c = a;
  c.file = "/photos/IMG_3.jpg";
  c.index = 0;
  result.reports = {a, b, c};
  return result;
}

TEST(RegistrationReport, WhatIsWrittenReadsBack) {
  const std::string json =
      RegistrationReportJson(TwoUsedOneDropped(), RegistrationOptions());
  auto parsed = ParseRegistrationReport(json);
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  const std::vector<PhotoReport> want = TwoUsedOneDropped().reports;
  ASSERT_EQ(parsed->size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) {
    const PhotoReport& got = (*parsed)[i];
    EXPECT_EQ(got.file, want[i].file);
    EXPECT_EQ(got.used, want[i].used);
    EXPECT_EQ(got.reason, want[i].reason);
    EXPECT_EQ(got.index, want[i].used ? want[i].index : -1);
    EXPECT_EQ(got.tags_found, want[i].tags_found);
    EXPECT_DOUBLE_EQ(got.reprojection_px, want[i].reprojection_px);
    EXPECT_EQ(got.posed, want[i].posed);
    EXPECT_DOUBLE_EQ(got.camera_distance_cm, want[i].camera_distance_cm);
    EXPECT_DOUBLE_EQ(got.camera_y_cm, want[i].camera_y_cm);
    EXPECT_DOUBLE_EQ(got.highlight_v, want[i].highlight_v);
    EXPECT_DOUBLE_EQ(got.blur_px, want[i].blur_px);
  }
}

TEST(RegistrationReport, MalformedReportsNameWhatIsWrong) {
  const std::string ok_used = R"({"file": "a.jpg", "used": true, "index": 0})";
  const struct {
    std::string json, expected;
  } cases[] = {
      {"", "not valid JSON"},
      {"{\"photos\": [", "not valid JSON"},
      {"{\"photos\": [{\"file\": \"\xff\", \"used\": false, \"reason\": "
       "\"x\"}]}",
       "not valid JSON"},
      {"[]", "the report must be an object"},
      {"{}", "photos must be an array"},
      {R"({"photos": {"file": "a"}})", "photos must be an array"},
      {R"({"photos": [7]})", "photos[0] must be an object"},
      {R"({"photos": [{"used": true, "index": 0}]})",
       "photos[0].file is missing"},
      {R"({"photos": [{"file": 3, "used": true, "index": 0}]})",
       "photos[0].file must be a string"},
      {R"({"photos": [{"file": "", "used": true, "index": 0}]})",
       "photos[0].file is empty"},
      {R"({"photos": [{"file": "a\nb", "used": true, "index": 0}]})",
       "photos[0].file holds a control character"},
      {R"({"photos": [{"file": "a", "used": "yes", "index": 0}]})",
       "photos[0].used must be true or false"},
      {R"({"photos": [{"file": "a", "used": true}]})",
       "photos[0].index is missing"},
      {R"({"photos": [{"file": "a", "used": true, "index": 1.5}]})",
       "photos[0].index must be an integer from 0 to 0"},
      {R"({"photos": [{"file": "a", "used": true, "index": -1}]})",
       "photos[0].index must be an integer"},
      {R"({"photos": [{"file": "a", "used": true,
                       "index": 18446744073709551615}]})",
       "photos[0].index must be an integer"},
      {"{\"photos\": [" + ok_used + ", " + ok_used + "]}",
       "photos[1].index 0 is used twice"},
      {R"({"photos": [{"file": "a", "used": true, "index": 1},
                      {"file": "b", "used": false, "reason": "blur"}]})",
       "photos give no used photo index 0 (indices must be 0..0)"},
      {R"({"photos": [{"file": "a", "used": true, "index": 1},
                      {"file": "b", "used": true, "index": 2},
                      {"file": "c", "used": false, "reason": "blur"}]})",
       "photos give no used photo index 0"},
      {R"({"photos": [{"file": "a", "used": false}]})",
       "photos[0].reason is missing"},
      {R"({"photos": [{"file": "a", "used": false, "reason": "x\u001b"}]})",
       "photos[0].reason holds a control character"},
      {R"({"photos": [{"file": "a", "used": false, "reason": "x",
                       "tags_found": 17}]})",
       "photos[0].tags_found must be an integer from 0 to 16"},
      {R"({"photos": [{"file": "a", "used": false, "reason": "x",
                       "reprojection_px": "big"}]})",
       "photos[0].reprojection_px must be a finite number"},
      {R"({"photos": [{"file": "a", "used": false, "reason": "x",
                       "reprojection_px": 1e999}]})",
       ""},  // either not JSON or not finite: refused
      {"{\"photos\": [" + ok_used.substr(0, ok_used.size() - 1) +
           R"(, "blur_px": 1}]})",
       "photos[0].camera_distance_cm is missing"},
      {"{\"photos\": [" + ok_used.substr(0, ok_used.size() - 1) +
           R"(, "blur_px": 1, "camera_distance_cm": 3, "highlight": {},
               "camera_pos_cm": [1, 2]}]})",
       "photos[0].camera_pos_cm must be [x, y, z]"},
      {"{\"photos\": [" + ok_used.substr(0, ok_used.size() - 1) +
           R"(, "blur_px": 1, "camera_distance_cm": 3, "highlight": {"u": 1},
               "camera_pos_cm": [1, 2, 3]}]})",
       "photos[0].highlight.v is missing"},
      {"{\"photos\": [{\"file\": \"" + std::string(5000, 'a') +
           "\", \"used\": true, \"index\": 0}]}",
       "photos[0].file is 5000 bytes; the limit is 4096"},
  };
  for (const auto& c : cases) {
    auto parsed = ParseRegistrationReport(c.json);
    ASSERT_FALSE(parsed.ok()) << c.json;
    EXPECT_EQ(parsed.status().code(), StatusCode::kInvalidArgument) << c.json;
    EXPECT_NE(parsed.status().message().find("report.json"), std::string::npos)
        << parsed.status().message();
    EXPECT_NE(parsed.status().message().find(c.expected), std::string::npos)
        << c.json << " -> " << parsed.status().message();
  }
}

TEST(RegistrationReport, DeepNestingIsRefusedNotACrash) {
  const std::string deep = "{\"photos\": [" + std::string(100000, '[') +
                           std::string(100000, ']') + "]}";
  auto parsed = ParseRegistrationReport(deep);
  EXPECT_FALSE(parsed.ok());
  EXPECT_NE(parsed.status().message().find("photos[0] must be an object"),
            std::string::npos)
      << parsed.status().message();
}

class CaptureReport : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() /
            ("mg-report-" + std::to_string(::getpid())))
               .string();
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void Write(const std::string& text) {
    std::ofstream(dir_ + "/report.json", std::ios::binary) << text;
  }
  std::string dir_;
};

TEST_F(CaptureReport, AbsentIsNoEntries) {
  auto reports = ReadCaptureRegistrationReport(dir_, 7);
  ASSERT_TRUE(reports.ok()) << reports.status().ToString();
  EXPECT_TRUE(reports->empty());
}

TEST_F(CaptureReport, UsedPhotosMustBeTheCapturesViews) {
  Write(RegistrationReportJson(TwoUsedOneDropped(), RegistrationOptions()));
  auto reports = ReadCaptureRegistrationReport(dir_, 2);
  ASSERT_TRUE(reports.ok()) << reports.status().ToString();
  EXPECT_EQ(reports->size(), 3u);
  auto mismatch = ReadCaptureRegistrationReport(dir_, 3);
  EXPECT_EQ(mismatch.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(mismatch.status().message().find(
                "lists 2 used photos; the capture has 3"),
            std::string::npos)
      << mismatch.status().message();
}

TEST_F(CaptureReport, OverTheSizeLimitIsRefusedUnread) {
  Write(std::string((1 << 20) + 1, ' '));
  auto reports = ReadCaptureRegistrationReport(dir_, 1);
  EXPECT_EQ(reports.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(reports.status().message().find("the limit is 1048576"),
            std::string::npos)
      << reports.status().message();
}

}  // namespace
}  // namespace mg
