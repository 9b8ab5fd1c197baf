// The exception wall (core/engine/catch_all.h): what is thrown becomes a
// Status with its message, allocation failures RESOURCE_EXHAUSTED; and
// Reconstruct returns such a Status instead of throwing.
#include "core/engine/catch_all.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <optional>
#include <stdexcept>

#include "core/engine/optim/reconstruct.h"
#include "tests/optim/test_scene.h"

namespace mg {
namespace {

TEST(CatchAll, ThrownBecomesStatusWithMessage) {
  Status s =
      CatchAll("parse", []() -> Status { throw std::out_of_range("stoi"); });
  EXPECT_EQ(s.code(), StatusCode::kInternal);
  EXPECT_EQ(s.message(), "parse: stoi");

  s = CatchAll("step", []() -> Status { throw std::bad_alloc(); });
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted);

  s = CatchAll("odd", []() -> Status { throw 42; });
  EXPECT_EQ(s.code(), StatusCode::kInternal);
  EXPECT_NE(s.message().find("unknown exception"), std::string::npos);

  StatusOr<int> v = CatchAll("value", []() -> StatusOr<int> { return 7; });
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(*v, 7);
}

TEST(CatchAll, TorchErrorsKeepTheirMessageWithoutBacktrace) {
  Status s = CatchAll("shapes", []() -> Status {
    torch::ones({2, 3}).matmul(torch::ones({2, 3}));
    return OkStatus();
  });
  EXPECT_EQ(s.code(), StatusCode::kInternal);
  EXPECT_NE(s.message().find("shapes: "), std::string::npos);
  EXPECT_EQ(s.message().find("frame #"), std::string::npos) << s.message();

  // LibTorch's CPU allocator reports exhaustion as a c10::Error.
  s = CatchAll("alloc", []() -> Status {
    TORCH_CHECK(false,
                "DefaultCPUAllocator: can't allocate memory: you "
                "tried to allocate 1099511627776 bytes.");
    return OkStatus();
  });
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted);
}

TEST(CatchAll, ReconstructReturnsInsteadOfThrowing) {
  // Photos of 4 views with the geometry of 3: indexing the lighting throws
  // inside the engine.
  Capture capture =
      testing::RenderedCapture(testing::ProceduralMaps(16), /*views=*/4);
  capture.lighting = testing::SevenLights(3);
  ReconstructOptions o;
  o.method = Method::kPerPixel;
  o.working_resolution = 16;
  o.iterations = 2;
  std::optional<StatusOr<ReconstructResult>> r;
  EXPECT_NO_THROW(
      r.emplace(Reconstruct(capture, nullptr, o, nullptr, nullptr)));
  ASSERT_TRUE(r.has_value());
  ASSERT_FALSE(r->ok());
  EXPECT_EQ(r->status().code(), StatusCode::kInternal);
  EXPECT_EQ(r->status().message().rfind("reconstruct: ", 0), 0u)
      << r->status().message();
}

}  // namespace
}  // namespace mg
