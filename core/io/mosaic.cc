#include "core/io/mosaic.h"

#include <torch/torch.h>

namespace mg {

torch::Tensor Mosaic(const torch::Tensor& tiles, int64_t cols) {
  using torch::indexing::Slice;
  const int64_t n = tiles.size(0), c = tiles.size(1);
  const int64_t h = tiles.size(2), w = tiles.size(3);
  const int64_t rows = (n + cols - 1) / cols;
  auto grid = torch::zeros({rows * cols, c, h, w}, tiles.options());
  grid.index_put_({Slice(0, n)}, tiles);
  return grid.view({rows, cols, c, h, w})
      .permute({2, 0, 3, 1, 4})
      .reshape({c, rows * h, cols * w});
}

}  // namespace mg
