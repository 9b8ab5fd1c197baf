#include "core/io/image_io.h"

#include <torch/torch.h>

#include <opencv2/imgcodecs.hpp>

#include "core/io/cv_tensor.h"

namespace mg {

StatusOr<torch::Tensor> ReadImageRgb(const std::string& path) {
  // IMREAD_COLOR applies the EXIF orientation; ANYDEPTH keeps 16 bits.
  MG_ASSIGN_OR_RETURN(cv::Mat mat,
                      ReadMat(path, cv::IMREAD_COLOR | cv::IMREAD_ANYDEPTH));
  return MatToTensor(mat, "image file " + path);  // [3,H,W]
}

Status WritePng(const std::string& path, const torch::Tensor& image,
                PngDepth depth) {
  if (image.dim() != 3 || (image.size(0) != 1 && image.size(0) != 3)) {
    return InvalidArgumentError("WritePng " + path +
                                ": expected [3,H,W] or [1,H,W], got " +
                                c10::str(image.sizes()));
  }
  const auto values = image.detach().cpu();
  if (!torch::isfinite(values).all().item<bool>()) {
    return InvalidArgumentError("WritePng " + path +
                                ": image has non-finite values");
  }
  const bool deep = depth == PngDepth::k16;
  const cv::Mat mat = deep ? IntTensorToMat(Quantize16(values), CV_16U)
                           : IntTensorToMat(Quantize8(values), CV_8U);
  try {
    if (!cv::imwrite(path, mat)) {
      return InvalidArgumentError("could not write " + path);
    }
  } catch (const cv::Exception& e) {
    return InvalidArgumentError("could not write " + path + ": " + e.what());
  }
  return OkStatus();
}

}  // namespace mg
