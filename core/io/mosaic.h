// Tiling images into one grid image (render mosaics, contact sheets).
#pragma once

#include <torch/types.h>

namespace mg {

// Tiles [N,C,H,W] into a grid of `cols` columns, black where empty:
// [C, rows*H, cols*W].
torch::Tensor Mosaic(const torch::Tensor& tiles, int64_t cols);

}  // namespace mg
