// Image dimensions read from the PNG/JPEG header alone, so pixel limits are
// checked before anything is decoded.
#pragma once

#include <cstdint>
#include <string>

#include "core/engine/status.h"

namespace mg::server {

struct ImageDims {
  int64_t width = 0, height = 0;
};

// INVALID_ARGUMENT naming the file when it is neither PNG nor JPEG or its
// header is truncated.
StatusOr<ImageDims> ReadImageDims(const std::string& path);

bool HasImageExtension(const std::string& name);

}  // namespace mg::server
