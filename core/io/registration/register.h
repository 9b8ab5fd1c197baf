// Registration: hand-held flash photos of the AprilTag frame -> a rectified,
// calibrated capture (shared/reference/capture-frame.md).
#pragma once

#include <string>
#include <vector>

#include "core/engine/capture.h"
#include "core/engine/status.h"

namespace mg {

struct RegistrationOptions {
  double size_cm = 0;    // measured outer extent of the marker ring
  double depth_cm = 0;   // material plane below the marker plane
  int full_resolution = 0;  // 0: crop's pixel size in the sharpest photo, <= 2048
  double crop_fraction = 1024.0 / 1600.0;  // public convention
  double max_reprojection_px = 3.0;
  int min_photos = 3;
};

struct PhotoReport {
  std::string file;
  bool used = false;
  std::string reason;       // why it was dropped
  int index = -1;           // position in the capture when used
  int tags_found = 0;
  double reprojection_px = -1;
  double camera_distance_cm = -1;
  double highlight_u = -1, highlight_v = -1;  // in the rectified crop, [0,1]
};

struct RegistrationResult {
  Capture capture;  // rectified photos at full resolution + geometry
  std::vector<PhotoReport> reports;  // one per input photo, input order
  std::string report_json;
};

StatusOr<RegistrationResult> RegisterPhotos(
    const std::vector<std::string>& files, const RegistrationOptions& options);

}  // namespace mg
