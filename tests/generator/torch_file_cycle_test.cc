// A pickle whose memo puts a container into itself (found by
// tests/fuzz/torch_file_fuzzer.cc) is refused, not loaded as a cycle of
// shared pointers that is never freed.
#include <gtest/gtest.h>

#include "core/engine/torch_file/torch_file.h"

namespace mg::torch_file {
namespace {

TEST(TorchFileCycle, SelfReferenceIsRefused) {
  auto loaded = Load(std::string(MG_SOURCE_DIR) +
                     "/tests/fuzz/corpus/torch_file/self_reference.pth");
  ASSERT_FALSE(loaded.ok());
  EXPECT_NE(loaded.status().message().find("contains itself"),
            std::string::npos)
      << loaded.status().ToString();
}

}  // namespace
}  // namespace mg::torch_file
