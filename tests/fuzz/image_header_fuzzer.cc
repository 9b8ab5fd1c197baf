// PNG/JPEG headers read for the pixel limits before anything is decoded.
#include <cstdint>

#include "server/upload/image_header.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = mg::fuzz::WriteInput("photo.png", data, size);
  auto dims = mg::server::ReadImageDims(path);
  if (!dims.ok()) {
    mg::fuzz::CheckRefusal(dims.status());
    return 0;
  }
  if (dims->width <= 0 || dims->height <= 0) __builtin_trap();
  return 0;
}
