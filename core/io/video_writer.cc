#include "core/io/video_writer.h"

#include <torch/torch.h>

#include <filesystem>
#include <opencv2/videoio.hpp>

#include "core/io/cv_tensor.h"

namespace mg {

namespace {

struct Container {
  const char* extension;
  const char* fourcc;
  int api;
};

// In order of preference; the last needs no FFmpeg.
constexpr Container kContainers[] = {
    {".mp4", "avc1", cv::CAP_FFMPEG},
    {".mp4", "mp4v", cv::CAP_FFMPEG},
    {".avi", "MJPG", cv::CAP_OPENCV_MJPEG},
};

// Writes every frame with one container; false if the writer does not
// open or leaves an empty file.
bool TryWrite(const std::vector<cv::Mat>& mats, const std::string& path,
              const Container& c, double fps) {
  cv::VideoWriter writer;
  try {
    const int fourcc = cv::VideoWriter::fourcc(c.fourcc[0], c.fourcc[1],
                                               c.fourcc[2], c.fourcc[3]);
    if (!writer.open(path, c.api, fourcc, fps, mats[0].size())) return false;
    for (const cv::Mat& m : mats) writer.write(m);
    writer.release();
  } catch (const cv::Exception&) {
    return false;
  }
  std::error_code ec;
  return std::filesystem::file_size(path, ec) > 0 && !ec;
}

}  // namespace

StatusOr<std::string> WriteVideo(const std::vector<torch::Tensor>& frames,
                                 const std::string& stem, double fps) {
  if (frames.empty())
    return InvalidArgumentError("video " + stem + ": no frames");
  std::vector<cv::Mat> mats;
  for (const torch::Tensor& f : frames) {
    if (f.dim() != 3 || f.size(0) != 3 ||
        !f.sizes().equals(frames[0].sizes()) || f.size(1) % 2 != 0 ||
        f.size(2) % 2 != 0) {
      return InvalidArgumentError(
          "video " + stem + ": frames must be [3,H,W] of one even size, got " +
          c10::str(f.sizes()));
    }
    mats.push_back(IntTensorToMat(Quantize8(f.detach().cpu()), CV_8U));
  }
  for (const Container& c : kContainers) {
    const std::string path = stem + c.extension;
    if (TryWrite(mats, path, c, fps)) return path;
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
  return InternalError("video " + stem +
                       ": no OpenCV video writer opened (mp4 or avi)");
}

}  // namespace mg
