// Conversions between OpenCV matrices (BGR, interleaved) and RGB tensors
// (planar), shared by the image, map and capture readers and writers.
#pragma once

#include <torch/types.h>

#include <opencv2/core.hpp>
#include <string>

#include "core/engine/status.h"

namespace mg {

// Reads an image file with cv::imread(flags). Refuses HEIC/HEIF (by name or
// by content) and reports a missing or undecodable file by path.
StatusOr<cv::Mat> ReadMat(const std::string& path, int flags);

// 8/16-bit matrix [H,W] or [H,W,3] (BGR) -> float32 [C,H,W] RGB in [0,1],
// dividing the stored integers by 255 or 65535.
StatusOr<torch::Tensor> MatToTensor(const cv::Mat& mat,
                                    const std::string& what);

// Matrix [H,W] or [H,W,C] (BGR) -> tensor [C,H,W] (RGB) holding the stored
// numbers: uint8 for 8-bit, int32 for 16-bit, float32 for float matrices.
torch::Tensor MatToChw(const cv::Mat& mat);

// The public quantisation floor(255 * clip(v, 0, 1)), computed in the
// tensor's own dtype, as uint8 of the same shape.
torch::Tensor Quantize8(const torch::Tensor& values);

// round(65535 * clip(v, 0, 1)) as int32 (values fit uint16).
torch::Tensor Quantize16(const torch::Tensor& values);

// [C,H,W] integer tensor (C = 1 or 3, RGB) -> cv::Mat of `cv_depth`, BGR.
cv::Mat IntTensorToMat(const torch::Tensor& chw, int cv_depth);

}  // namespace mg
