// The public capture JSON (docs: core/io/capture_io.h), one of the JSON
// formats a capture can come in; registration_report_fuzzer.cc has the
// other (report.json).
#include <cstdint>

#include "core/io/capture_io.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = mg::fuzz::WriteInput("capture.json", data, size);
  mg::CaptureLoadOptions options;
  options.load_images = false;
  auto capture = mg::LoadCapture(path, options);
  if (!capture.ok()) {
    mg::fuzz::CheckRefusal(capture.status());
    return 0;
  }
  if (capture->lighting.num_views() < 1) __builtin_trap();
  return 0;
}
