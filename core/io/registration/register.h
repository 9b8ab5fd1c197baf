// Registration: hand-held flash photos of the AprilTag frame -> a rectified,
// calibrated capture (shared/reference/capture-frame.md,
// docs/capture-guide.md).
#pragma once

#include <string>
#include <vector>

#include "core/engine/capture.h"
#include "core/engine/status.h"
#include "core/io/registration/tag_detector.h"

namespace mg {

struct RegistrationOptions {
  double size_cm = 0;   // measured outer extent of the marker ring
  double depth_cm = 0;  // material plane below the marker plane
  // 0: the crop's pixel size in the sharpest photo, at most 2048.
  int full_resolution = 0;
  double crop_fraction = 1024.0 / 1600.0;  // public convention
  double max_reprojection_px = 3.0;
  int min_photos = 3;
  int min_tags = 12;         // of the 16; fewer: "tags missing"
  double max_blur_px = 2.0;  // Gaussian sigma at the output resolution
  TagDetectorKind detector = TagDetectorKind::kAprilTag;
};

struct PhotoReport {
  std::string file;
  bool used = false;
  std::string reason;  // why it was dropped
  int index = -1;      // position in the capture when used
  int tags_found = 0;
  double reprojection_px = -1;
  double camera_distance_cm = -1;
  double highlight_u = -1, highlight_v = -1;  // in the rectified crop, [0,1]
  double blur_px = -1;  // Gaussian sigma at the output resolution
  double camera_x_cm = 0, camera_y_cm = 0, camera_z_cm = 0;  // world frame
  bool posed = false;  // camera position and highlight are known
};

// The jointly calibrated camera (photo pixels, OpenCV's distortion model).
struct CameraReport {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double k1 = 0, k2 = 0;
};

struct RegistrationResult {
  Capture capture;  // rectified photos at full resolution + geometry
  std::vector<PhotoReport> reports;  // one per input photo, input order
  CameraReport camera;
  std::string report_json;  // report.json (report_json.h)
};

// The option and photo-list checks RegisterPhotos starts with
// (INVALID_ARGUMENT naming the option), for callers that check early.
Status ValidateRegistrationOptions(const std::vector<std::string>& files,
                                   const RegistrationOptions& options);

// Errors: unreadable, corrupt or HEIC files (INVALID_ARGUMENT / NOT_FOUND,
// naming the file), bad options (INVALID_ARGUMENT), fewer than min_photos
// usable photos (FAILED_PRECONDITION listing every photo's reason).
StatusOr<RegistrationResult> RegisterPhotos(
    const std::vector<std::string>& files, const RegistrationOptions& options);

}  // namespace mg
