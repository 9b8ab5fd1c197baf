// Reading and writing photos and renders with OpenCV, as RGB float tensors.
#pragma once

#include <torch/types.h>

#include <string>

#include "core/engine/status.h"

namespace mg {

// Reads an 8/16-bit PNG or JPEG (EXIF orientation honoured) as [3,H,W]
// float32 RGB in [0,1], values as stored (no gamma conversion). HEIC and
// unreadable files are errors naming the file.
StatusOr<torch::Tensor> ReadImageRgb(const std::string& path);

enum class PngDepth { k8, k16 };

// Writes [3,H,W] (or [1,H,W] grayscale) values in [0,1] as PNG.
// 8-bit uses the public quantisation floor(255 * clip(v, 0, 1)).
Status WritePng(const std::string& path, const torch::Tensor& image,
                PngDepth depth = PngDepth::k8);

}  // namespace mg
