// SVBRDF map files: the public 8-bit PNGs (dif, nom, rgh, spe, tex mosaic)
// and a lossless float file so nothing is lost between stages.
#pragma once

#include <torch/types.h>

#include <string>

#include "core/engine/status.h"

namespace mg {

// maps: encoded [1,9,H,W] (or [9,H,W]). Writes dif.png, nom.png, rgh.png,
// spe.png and tex.png with the public quantisation (docs/model-format.md §3.4).
Status WriteMapPngs(const torch::Tensor& maps, const std::string& dir);

// Reads the four PNGs back to encoded [1,9,H,W] (§3.5). resolution 0 keeps
// the files' size; otherwise resized (Lanczos-4 in 8-bit when public).
StatusOr<torch::Tensor> ReadMapPngs(const std::string& dir,
                                    int64_t resolution = 0,
                                    bool public_resize = false);

// Lossless float32 maps (`maps.f32`: small header + C-order data).
Status WriteMapsFloat(const torch::Tensor& maps, const std::string& path);
StatusOr<torch::Tensor> ReadMapsFloat(const std::string& path);

// Renders [N,3,H,W] in [0,1] as NN.png (+ all.png mosaic).
Status WriteRenders(const torch::Tensor& renders, const std::string& dir,
                    bool png16 = false);

}  // namespace mg
