// Writing generated materials: public map PNGs, a flash render, and the
// per-material tiles of a mosaic (render, diffuse, normal, roughness,
// specular), as the paper's Fig. 2 / Fig. 16 strips.
#pragma once

#include <torch/types.h>

#include <string>
#include <vector>

#include "core/engine/flash_renderer.h"
#include "core/engine/status.h"

namespace mgmodel {

// Prints "mgmodel: <status>" to stderr and returns 1.
int Fail(const mg::Status& status);

// One flash collocated with the camera 17 cm above a 10.88 cm frame (the
// public capture defaults), `resolution`^2 pixels.
mg::FlashRenderer MakeFlashRenderer(int64_t resolution, double light_power);

// raw [1,9,H,W] generator output: clamps as latent_to_textures and writes
// the public map PNGs into dir.
mg::Status WriteMaps(const torch::Tensor& raw, const std::string& dir);

// WriteMaps plus render.png under the flash; returns the mosaic row
// [3,H,5W].
mg::StatusOr<torch::Tensor> WriteMaterial(const torch::Tensor& raw,
                                          const mg::FlashRenderer& renderer,
                                          const std::string& dir);

// Stacks mosaic rows vertically and writes the PNG.
mg::Status WriteMosaic(const std::vector<torch::Tensor>& rows,
                       const std::string& path);

}  // namespace mgmodel
