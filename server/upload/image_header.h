// Image dimensions read from the PNG/JPEG header alone, so pixel limits are
// checked before anything is decoded.
#pragma once

#include <cstdint>
#include <string>

#include "core/engine/status.h"

namespace mg::server {

struct ImageDims {
  int64_t width = 0, height = 0;
  int bytes_per_sample = 1;  // 2 for 16-bit PNG and 12-bit JPEG
};

// INVALID_ARGUMENT naming the file when it is neither PNG nor JPEG or its
// header is truncated.
StatusOr<ImageDims> ReadImageDims(const std::string& path);

bool HasImageExtension(const std::string& name);

}  // namespace mg::server
