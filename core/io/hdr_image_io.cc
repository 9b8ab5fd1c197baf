#include "core/io/hdr_image_io.h"

#include <torch/torch.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/io/cv_tensor.h"

namespace mg {

namespace {

bool HasHdrExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext == ".hdr" || ext == ".exr";
}

}  // namespace

StatusOr<torch::Tensor> ReadHdrImage(const std::string& path) {
  if (!HasHdrExtension(path)) {
    return InvalidArgumentError("HDR image " + path +
                                ": expected a Radiance .hdr or OpenEXR .exr");
  }
  MG_ASSIGN_OR_RETURN(cv::Mat mat,
                      ReadMat(path, cv::IMREAD_COLOR | cv::IMREAD_ANYDEPTH));
  if (mat.depth() != CV_32F) {
    return InvalidArgumentError("HDR image " + path +
                                " did not decode to floating point");
  }
  return MatToChw(mat).contiguous();  // [3,H,W] float32 RGB
}

Status WriteHdrImage(const std::string& path, const torch::Tensor& image) {
  if (!HasHdrExtension(path)) {
    return InvalidArgumentError("HDR image " + path +
                                ": the name must end in .hdr or .exr");
  }
  if (image.dim() != 3 || image.size(0) != 3) {
    return InvalidArgumentError("HDR image " + path +
                                ": expected [3,H,W], got " +
                                c10::str(image.sizes()));
  }
  auto hwc = image.detach()
                 .to(torch::kCPU, torch::kFloat32)
                 .permute({1, 2, 0})
                 .contiguous();
  if (!torch::isfinite(hwc).all().item<bool>()) {
    return InvalidArgumentError("HDR image " + path +
                                ": image has non-finite values");
  }
  cv::Mat rgb(static_cast<int>(hwc.size(0)), static_cast<int>(hwc.size(1)),
              CV_32FC3, hwc.data_ptr<float>());
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  try {
    if (cv::imwrite(path, bgr)) return OkStatus();
  } catch (const cv::Exception& e) {
    return InvalidArgumentError("could not write " + path + ": " + e.what());
  }
  return InvalidArgumentError("could not write " + path);
}

}  // namespace mg
