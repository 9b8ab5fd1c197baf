// Absolute blur of a photo, measured on the frame's tags: each tag is
// rectified at the photo's own scale and compared with the known tag
// pattern blurred by Gaussians of increasing width; the best fit wins.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "core/io/registration/calibration.h"

namespace mg {

// Gaussian blur sigma on the marker plane in cm (median over the tags
// given), covering defocus, motion and the lens; gray8 is the photo.
double EstimateBlurCm(const cv::Mat& gray8, const CameraModel& camera,
                      const FramePose& pose, const std::vector<int>& tag_ids,
                      double unit_cm);

}  // namespace mg
