// The four calibration files of a registered capture, from one input: its
// pieces between NUL bytes are camera_pos, light_pos, image_size and
// light_power, and the first byte of a fifth piece the expected view count
// (byte % 66 - 1, so -1 "any" to 64; no fifth piece: any).
#include <cstdint>
#include <string>
#include <vector>

#include "core/io/capture_io.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> pieces(1);
  for (char c : input) {
    if (c == '\0' && pieces.size() < 5) {
      pieces.emplace_back();
    } else {
      pieces.back() += c;
    }
  }
  pieces.resize(5);
  const char* names[] = {"camera_pos.txt", "light_pos.txt", "image_size.txt",
                         "light_power.txt"};
  for (int i = 0; i < 4; ++i) {
    mg::fuzz::WriteInput(names[i], pieces[i].data(), pieces[i].size());
  }
  const int64_t expected =
      pieces[4].empty() ? -1 : static_cast<uint8_t>(pieces[4][0]) % 66 - 1;
  auto lighting = mg::LoadLighting(mg::fuzz::InputDir(), expected);
  if (!lighting.ok()) {
    mg::fuzz::CheckRefusal(lighting.status(), ".txt");
    return 0;
  }
  if (lighting->num_views() < 1) __builtin_trap();
  if (expected >= 0 && lighting->num_views() != expected) __builtin_trap();
  return 0;
}
