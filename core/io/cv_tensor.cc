#include "core/io/cv_tensor.h"

#include <torch/torch.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace mg {
namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return s;
}

// HEIC/HEIF files are ISO-BMFF boxes: "ftyp" at offset 4, then a brand.
bool LooksLikeHeif(const std::string& path) {
  const std::string ext = Lower(std::filesystem::path(path).extension());
  if (ext == ".heic" || ext == ".heif" || ext == ".hif") return true;
  std::ifstream in(path, std::ios::binary);
  char head[12] = {};
  if (!in.read(head, sizeof(head))) return false;
  if (std::string(head + 4, 4) != "ftyp") return false;
  const std::string brand(head + 8, 4);
  return brand == "heic" || brand == "heix" || brand == "heif" ||
         brand == "mif1" || brand == "msf1" || brand == "hevc";
}

}  // namespace

StatusOr<cv::Mat> ReadMat(const std::string& path, int flags) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return NotFoundError("image file " + path + " does not exist");
  }
  if (LooksLikeHeif(path)) {
    return InvalidArgumentError(
        "image file " + path +
        " is HEIC/HEIF, which is not supported; export the photo as JPEG or "
        "PNG (e.g. iPhone: Settings > Camera > Formats > Most Compatible)");
  }
  cv::Mat mat;
  try {
    mat = cv::imread(path, flags);
  } catch (const cv::Exception& e) {
    return InvalidArgumentError("image file " + path +
                                " could not be decoded: " + e.what());
  }
  if (mat.empty()) {
    return InvalidArgumentError("image file " + path +
                                " could not be decoded as PNG or JPEG");
  }
  return mat;
}

torch::Tensor MatToChw(const cv::Mat& mat) {
  cv::Mat rgb;
  if (mat.channels() == 3) {
    cv::cvtColor(mat, rgb, cv::COLOR_BGR2RGB);
  } else if (mat.channels() == 4) {
    cv::cvtColor(mat, rgb, cv::COLOR_BGRA2RGBA);
  } else {
    rgb = mat.clone();
  }
  if (!rgb.isContinuous()) rgb = rgb.clone();
  auto dtype = torch::kUInt8;
  cv::Mat widened = rgb;
  if (rgb.depth() == CV_16U) {
    rgb.convertTo(widened, CV_32S);  // LibTorch 1.13 has no uint16
    dtype = torch::kInt32;
  } else if (rgb.depth() == CV_32F) {
    dtype = torch::kFloat32;
  }
  auto hwc = torch::from_blob(
      widened.data, {widened.rows, widened.cols, widened.channels()}, dtype);
  // [C,H,W]; the clone owns its memory (the Mat's buffer dies here).
  return hwc.permute({2, 0, 1}).clone(torch::MemoryFormat::Contiguous);
}

StatusOr<torch::Tensor> MatToTensor(const cv::Mat& mat,
                                    const std::string& what) {
  double scale = 0;
  if (mat.depth() == CV_8U) {
    scale = 255.0;
  } else if (mat.depth() == CV_16U) {
    scale = 65535.0;
  } else {
    return InvalidArgumentError(what +
                                ": only 8-bit and 16-bit images are supported");
  }
  // One float copy, filled plane by plane from the decoded image: a 50 MP
  // 16-bit photo would otherwise pass through four full-size copies
  // (server/jobs/admission.cc prices this one).
  const int channels = mat.channels();
  torch::Tensor chw =
      torch::empty({channels, mat.rows, mat.cols}, torch::kFloat32);
  std::vector<cv::Mat> planes;
  cv::split(mat, planes);  // B, G, R[, A] at the source depth
  for (int c = 0; c < channels; ++c) {
    // OpenCV's BGR(A) order to RGB(A).
    const int from = (channels >= 3 && c < 3) ? 2 - c : c;
    cv::Mat plane(mat.rows, mat.cols, CV_32F, chw[c].data_ptr<float>());
    planes[from].convertTo(plane, CV_32F);
    planes[from].release();
  }
  return chw.div_(scale);
}

torch::Tensor Quantize8(const torch::Tensor& values) {
  return values.clamp(0, 1).mul(255).floor().to(torch::kUInt8);
}

torch::Tensor Quantize16(const torch::Tensor& values) {
  return values.clamp(0, 1).mul(65535).round().to(torch::kInt32);
}

cv::Mat IntTensorToMat(const torch::Tensor& chw, int cv_depth) {
  const auto hwc = chw.permute({1, 2, 0}).contiguous();  // [H,W,C]
  const int rows = static_cast<int>(hwc.size(0));
  const int cols = static_cast<int>(hwc.size(1));
  const int channels = static_cast<int>(hwc.size(2));
  cv::Mat mat;
  if (cv_depth == CV_8U) {
    const auto u8 = hwc.to(torch::kUInt8).contiguous();
    mat = cv::Mat(rows, cols, CV_MAKETYPE(CV_8U, channels), u8.data_ptr())
              .clone();
  } else {
    const auto i32 = hwc.to(torch::kInt32).contiguous();
    cv::Mat(rows, cols, CV_MAKETYPE(CV_32S, channels), i32.data_ptr())
        .convertTo(mat, CV_MAKETYPE(CV_16U, channels));
  }
  if (channels == 3) cv::cvtColor(mat, mat, cv::COLOR_RGB2BGR);
  return mat;
}

}  // namespace mg
