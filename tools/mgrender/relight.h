// mgrender --envmap: relit stills and turntables under an environment map
// (core/engine/ibl_renderer.h), without a capture or flash preset.
#pragma once

#include <string>

#include "core/engine/ibl_renderer.h"
#include "core/engine/status.h"

namespace mg {

struct RelightOptions {
  std::string envmap;  // .hdr/.exr file or "default"
  std::string out;
  std::string format = "png8";  // png8, png16 or exr (linear)
  std::string device = "cpu";
  int turntable = 0;        // frames; 0 = one still
  double rotation_deg = 0;  // of the still
  double exposure_stops = 0;
  IblOptions ibl;
};

// Writes OUT/relit.{png,exr} for a still; for a turntable of N frames
// OUT/turntable/NNN.{png,exr} in `format`, OUT/turntable_NNN.png (8-bit,
// the video's frames), OUT/contact_sheet.jpg and OUT/turntable.mp4.
Status RunRelight(const torch::Tensor& maps, const RelightOptions& options);

}  // namespace mg
