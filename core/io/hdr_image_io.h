// Linear floating-point RGB images: Radiance .hdr and OpenEXR .exr through
// OpenCV (environment maps, linear renders).
#pragma once

#include <torch/types.h>

#include <string>

#include "core/engine/status.h"

namespace mg {

// Reads a .hdr or .exr file as float32 [3,H,W] linear RGB, values as
// stored. Other formats and unreadable files are errors naming the file.
StatusOr<torch::Tensor> ReadHdrImage(const std::string& path);

// Writes [3,H,W] finite values as .hdr (RGBE) or .exr (32-bit float),
// chosen by the extension.
Status WriteHdrImage(const std::string& path, const torch::Tensor& image);

}  // namespace mg
