// Resampling of photos and maps [N,C,H,W] to a square size.
#pragma once

#include <torch/types.h>

namespace mg {

enum class ResampleFilter {
  // Shrinking: each output pixel is the mean of the source area it covers
  // (exact for integer factors, adaptive windows otherwise), so a photo
  // shrinks to what a lower-resolution sensor would see: no aliasing and no
  // ringing. Enlarging: bicubic, clamped to [0,1].
  kArea,
  // The public code's OpenCV Lanczos-4 (8 taps at the source's pitch in
  // both directions, edge pixels repeated past the border) on 8-bit values,
  // rounded back to 8 bits. Not antialiased when shrinking, as the public
  // code. The same size is returned unchanged (the photos were 8-bit when
  // loaded).
  kLanczos4Uint8,
};

// images [N,C,H,W] float in [0,1] -> [N,C,res,res].
torch::Tensor ResampleImages(const torch::Tensor& images, int64_t res,
                             ResampleFilter filter = ResampleFilter::kArea);

}  // namespace mg
