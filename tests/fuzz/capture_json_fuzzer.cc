// The public capture JSON (docs: core/io/capture_io.h). The server never
// parses registration reports (report.json is only written), so this is
// the JSON a client can hand the code.
#include <cstdint>

#include "core/io/capture_io.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = mg::fuzz::WriteInput("capture.json", data, size);
  mg::CaptureLoadOptions options;
  options.load_images = false;
  (void)mg::LoadCapture(path, options);
  return 0;
}
