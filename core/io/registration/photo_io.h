// Reading the hand-held photos: 8/16-bit PNG and JPEG, EXIF orientation
// applied, HEIC refused with a message.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "core/engine/status.h"

namespace mg {

// The photo as stored, upright: BGR, CV_8UC3 or CV_16UC3.
StatusOr<cv::Mat> ReadPhoto(const std::string& path);

// 8-bit grey for tag detection (16-bit photos are scaled down).
cv::Mat PhotoToGray8(const cv::Mat& photo);

// BGR float32 in [0,1], values as stored (no gamma conversion).
cv::Mat PhotoToFloatBgr(const cv::Mat& photo);

}  // namespace mg
