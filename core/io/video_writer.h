// Short videos of rendered frames through OpenCV's VideoWriter.
#pragma once

#include <torch/types.h>

#include <string>
#include <vector>

#include "core/engine/status.h"

namespace mg {

// Writes frames ([3,H,W] gamma-encoded in [0,1], one size, H and W even)
// as `stem`.mp4, H.264 ('avc1') or else MPEG-4 part 2 ('mp4v'), both
// through OpenCV's FFmpeg backend. When neither opens (an OpenCV without
// FFmpeg) it writes Motion-JPEG `stem`.avi with OpenCV's built-in writer.
// Returns the path written.
StatusOr<std::string> WriteVideo(const std::vector<torch::Tensor>& frames,
                                 const std::string& stem, double fps);

}  // namespace mg
