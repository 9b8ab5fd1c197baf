// The relit outputs of a reconstruction (docs/maps.md, "Relit previews"):
// preview.png, one frame of the maps on a square under the built-in studio
// seen 30 degrees off the normal, and on request turntable.mp4, one full
// turn of the square about its normal.
#pragma once

#include <torch/types.h>

#include <string>
#include <vector>

#include "core/engine/ibl_renderer.h"
#include "core/engine/status.h"

namespace mg {

inline constexpr int64_t kPreviewResolution = 512;

// Frames per second that make one turn of `frames` frames last about 4 s.
double TurntableFps(int frames);

// Gamma-encoded frames [3,R,R] (CPU) of one turn in `frames` steps, frame
// i turned by 360 i / frames degrees.
std::vector<torch::Tensor> RenderTurntable(const IblRenderer& renderer,
                                           const torch::Tensor& maps,
                                           int frames);

// Writes DIR/preview.png and, for turntable_frames > 0, the turntable video
// (DIR/turntable.mp4; see video_writer.h for the fallback), `resolution`
// pixels square. maps: encoded [1,9,H,W] on the device to render on.
Status WriteRelitPreview(const torch::Tensor& maps, const std::string& dir,
                         int turntable_frames,
                         int64_t resolution = kPreviewResolution);

}  // namespace mg
