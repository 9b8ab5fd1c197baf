// The four calibration files of a registered capture, each from the input.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdint>

#include "core/io/capture_io.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider input(data, size);
  for (const char* name : {"camera_pos.txt", "light_pos.txt", "image_size.txt",
                           "light_power.txt"}) {
    const std::string text = input.ConsumeRandomLengthString(4096);
    mg::fuzz::WriteInput(name, text.data(), text.size());
  }
  const int64_t expected = input.ConsumeIntegralInRange<int64_t>(-1, 64);
  auto lighting = mg::LoadLighting(mg::fuzz::InputDir(), expected);
  if (lighting.ok() && lighting->num_views() < 1) __builtin_trap();
  return 0;
}
