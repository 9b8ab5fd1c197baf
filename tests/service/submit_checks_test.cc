// The submit-side checks in isolation: free-text bounds, file and photo
// names, declared sizes, the request hash behind idempotency keys,
// constant-time tokens and the data-directory lock. No server and no
// harness: scripts/test --sanitize builds this file alone.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <limits>

#include "core/io/capture_io.h"
#include "server/api/auth.h"
#include "server/api/request_hash.h"
#include "server/app/data_dir_lock.h"
#include "server/jobs/job_options.h"
#include "server/upload/upload_receiver.h"
#include "server/util/error_reason.h"
#include "server/util/utf8.h"

namespace mg::server {
namespace {

namespace fs = std::filesystem;

std::string TempDir() {
  std::string tmpl = (fs::temp_directory_path() / "mg-checks-XXXXXX").string();
  return mkdtemp(tmpl.data());
}

pb::SubmitHeader Registered(int photos) {
  pb::SubmitHeader h;
  h.mutable_options()->set_method(pb::PERPIXEL);
  for (int i = 0; i < photos; ++i) {
    pb::FileInfo* f = h.add_files();
    f->set_name("0" + std::to_string(i) + ".png");
    f->set_size(100);
  }
  for (const char* name : kCalibrationFiles) {
    pb::FileInfo* f = h.add_files();
    f->set_name(name);
    f->set_size(10);
  }
  return h;
}

Status Check(const pb::SubmitHeader& h, UploadLimits limits = {}) {
  return UploadReceiver(h, "/nonexistent", limits).CheckHeader();
}

TEST(Utf8, AcceptsWellFormedRefusesTheRest) {
  EXPECT_TRUE(IsValidUtf8("plain"));
  EXPECT_TRUE(IsValidUtf8("caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80"));
  EXPECT_FALSE(IsValidUtf8("\xC3"));              // truncated
  EXPECT_FALSE(IsValidUtf8("\xC0\xAF"));          // overlong '/'
  EXPECT_FALSE(IsValidUtf8("\xED\xA0\x80"));      // surrogate
  EXPECT_FALSE(IsValidUtf8("\xF4\x90\x80\x80"));  // above U+10FFFF
  EXPECT_FALSE(IsValidUtf8("\x80"));
  EXPECT_TRUE(HasControlCharacter("a\nb"));
  EXPECT_FALSE(HasControlCharacter("a b"));
}

TEST(SubmitHeader, TextFieldsAreBoundedAndNamed) {
  pb::SubmitHeader h = Registered(3);
  EXPECT_TRUE(Check(h).ok());
  h.set_label(std::string(257, 'a'));
  Status s = Check(h);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("label"), std::string::npos) << s.message();
  ASSERT_EQ(DetailOf(s).violations.size(), 1u);
  EXPECT_EQ(DetailOf(s).violations[0].field, "label");
  h.set_label(std::string(256, 'a'));
  EXPECT_TRUE(Check(h).ok());
  h.set_label("bad \xFF utf8");
  EXPECT_EQ(Check(h).code(), StatusCode::kInvalidArgument);
  h.set_label("");
  h.set_idempotency_key(std::string(129, 'k'));
  s = Check(h);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("idempotency_key"), std::string::npos);
  h.set_idempotency_key("line\nbreak");
  EXPECT_EQ(Check(h).code(), StatusCode::kInvalidArgument);
}

TEST(SubmitHeader, PhotoNamesAreViewNumbers) {
  pb::SubmitHeader h = Registered(3);
  h.mutable_files(0)->set_name("99999999999.png");
  Status s = Check(h);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("99999999999.png"), std::string::npos);
  EXPECT_EQ(DetailOf(s).reason, Reason::kInvalidCapture);
  h.mutable_files(0)->set_name("cover.png");
  EXPECT_EQ(Check(h).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(DetailOf(Check(h)).reason, Reason::kInvalidCapture);
  h.mutable_files(0)->set_name(std::string(300, '1') + ".png");
  s = Check(h);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_LT(s.message().size(), 200u);  // the name is not echoed back
  h.mutable_files(0)->set_name("../00.png");
  EXPECT_EQ(Check(h).code(), StatusCode::kInvalidArgument);
  // Raw photos keep their camera's names.
  pb::SubmitHeader raw;
  raw.mutable_raw_photos()->set_frame_size_cm(20);
  raw.add_files()->set_name("IMG_1234.JPG");
  raw.mutable_files(0)->set_size(5);
  EXPECT_TRUE(Check(raw).ok());
}

TEST(SubmitHeader, LimitsAreResourceExhaustedAndSizesSaturate) {
  UploadLimits limits;
  limits.max_images = 2;
  Status s = Check(Registered(3), limits);
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(s.message().find("--max-images"), std::string::npos);
  EXPECT_EQ(DetailOf(s).reason, Reason::kTooManyImages);
  pb::SubmitHeader h = Registered(3);
  h.mutable_files(0)->set_size(INT64_MAX);
  h.mutable_files(1)->set_size(INT64_MAX);
  EXPECT_EQ(DetailOf(Check(h)).reason, Reason::kUploadTooLarge);
  h.mutable_files(0)->set_size(-5);
  EXPECT_EQ(Check(h).code(), StatusCode::kInvalidArgument);
}

TEST(PhotoViewIndex, ParsesWithoutThrowing) {
  EXPECT_EQ(*PhotoViewIndex("07.png").value(), 7);
  EXPECT_EQ(*PhotoViewIndex("12.JPEG").value(), 12);
  EXPECT_FALSE(PhotoViewIndex("camera_pos.txt").value().has_value());
  EXPECT_EQ(PhotoViewIndex("99999999999.png").status().code(),
            StatusCode::kInvalidArgument);
}

TEST(JobOptions, CaptureDependentChecksNameTheOption) {
  pb::JobOptions o;
  o.set_holdout(3);
  Status s = ValidateJobForCapture(o, 3);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("options.holdout"), std::string::npos);
  EXPECT_TRUE(ValidateJobForCapture(o, 4).ok());
  o.set_time_budget_s(std::numeric_limits<double>::infinity());
  EXPECT_EQ(ValidateJobOptions(o).code(), StatusCode::kInvalidArgument);
  pb::RawPhotos raw;
  raw.set_frame_size_cm(10);
  raw.set_frame_depth_cm(10);  // the material cannot lie below the frame
  EXPECT_EQ(ValidateRegistrationOptions({"a.jpg"}, RegistrationOptionsFor(raw))
                .code(),
            StatusCode::kInvalidArgument);
}

TEST(RequestHash, HeaderPartDecidesBeforeTheUpload) {
  pb::SubmitHeader a = Registered(3);
  pb::SubmitHeader b = a;
  b.set_label("other");
  const std::string ha = HeaderHash(a), hb = HeaderHash(b);
  EXPECT_NE(ha, hb);
  // File order does not matter; defaults filled in do not either.
  pb::SubmitHeader c = a;
  std::swap(*c.mutable_files(0), *c.mutable_files(1));
  c.mutable_options()->set_init(pb::ADAPTIVE);
  EXPECT_EQ(HeaderHash(c), ha);
  const std::string stored = RequestHash(ha, "content");
  EXPECT_TRUE(SameHeader(stored, ha));
  EXPECT_FALSE(SameHeader(stored, hb));
  EXPECT_TRUE(SameHeader("", hb));  // records from before the hash
}

TEST(TokenAuth, MatchesWholeTokensOnly) {
  const std::string dir = TempDir();
  std::ofstream(dir + "/tokens") << "alice-token alice\nbob-token bob\n";
  auto auth = TokenAuth::FromFile(dir + "/tokens");
  ASSERT_TRUE(auth.ok()) << auth.status().ToString();
  EXPECT_EQ(auth->TenantOf("alice-token"), "alice");
  EXPECT_EQ(auth->TenantOf("bob-token"), "bob");
  EXPECT_EQ(auth->TenantOf("alice-toke"), "");
  EXPECT_EQ(auth->TenantOf("alice-token "), "");
  EXPECT_EQ(auth->TenantOf(""), "");
  fs::remove_all(dir);
}

TEST(DataDirLock, SecondHolderIsRefusedUntilTheFirstLetsGo) {
  const std::string dir = TempDir();
  {
    auto first = DataDirLock::Acquire(dir);
    ASSERT_TRUE(first.ok()) << first.status().ToString();
    auto second = DataDirLock::Acquire(dir);
    EXPECT_EQ(second.status().code(), StatusCode::kFailedPrecondition);
    EXPECT_NE(second.status().message().find("pid " + std::to_string(getpid())),
              std::string::npos)
        << second.status().message();
  }
  EXPECT_TRUE(DataDirLock::Acquire(dir).ok());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mg::server
