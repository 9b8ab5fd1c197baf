#include "core/io/registration/photo_io.h"

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace mg {
namespace {

enum class PhotoFormat { kPng, kJpeg, kHeic, kUnknown };

PhotoFormat SniffFormat(const std::string& head) {
  if (head.size() >= 8 && head.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0) {
    return PhotoFormat::kPng;
  }
  if (head.size() >= 3 && head.compare(0, 3, "\xFF\xD8\xFF") == 0) {
    return PhotoFormat::kJpeg;
  }
  // ISO-BMFF "ftyp" box with a HEIF brand (heic, heix, mif1, msf1, hevc...).
  if (head.size() >= 12 && head.compare(4, 4, "ftyp") == 0) {
    const std::string brand = head.substr(8, 4);
    if (brand == "heic" || brand == "heix" || brand == "hevc" ||
        brand == "hevx" || brand == "mif1" || brand == "msf1" ||
        brand == "heim" || brand == "heis") {
      return PhotoFormat::kHeic;
    }
  }
  return PhotoFormat::kUnknown;
}

}  // namespace

StatusOr<cv::Mat> ReadPhoto(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFoundError("photo " + path + ": cannot open file");
  std::string head(16, '\0');
  in.read(&head[0], head.size());
  head.resize(in.gcount());
  switch (SniffFormat(head)) {
    case PhotoFormat::kHeic:
      return InvalidArgumentError(
          "photo " + path +
          ": HEIC/HEIF is not supported; export the photo as JPEG or PNG "
          "(on iPhone: Settings > Camera > Formats > Most Compatible)");
    case PhotoFormat::kUnknown:
      return InvalidArgumentError("photo " + path + ": not a PNG or JPEG file");
    default:
      break;
  }
  cv::Mat photo;
  try {
    // IMREAD_COLOR (without IMREAD_UNCHANGED) applies the EXIF orientation.
    photo = cv::imread(path, cv::IMREAD_COLOR | cv::IMREAD_ANYDEPTH);
  } catch (const cv::Exception& e) {
    return InvalidArgumentError("photo " + path + ": " + e.what());
  }
  if (photo.empty()) {
    return InvalidArgumentError("photo " + path +
                                ": corrupt or truncated image data");
  }
  if (photo.depth() != CV_8U && photo.depth() != CV_16U) {
    return InvalidArgumentError("photo " + path +
                                ": only 8- and 16-bit images are supported");
  }
  return photo;
}

cv::Mat PhotoToGray8(const cv::Mat& photo) {
  cv::Mat gray;
  cv::cvtColor(photo, gray, cv::COLOR_BGR2GRAY);
  if (gray.depth() == CV_16U) gray.convertTo(gray, CV_8U, 255.0 / 65535.0);
  return gray;
}

cv::Mat PhotoToFloatBgr(const cv::Mat& photo) {
  cv::Mat out;
  photo.convertTo(out, CV_32F,
                  photo.depth() == CV_16U ? 1.0 / 65535 : 1.0 / 255);
  return out;
}

}  // namespace mg
