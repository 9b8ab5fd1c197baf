#include "core/io/registration/register.h"

#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/engine/catch_all.h"
#include "core/io/registration/blur_estimate.h"
#include "core/io/registration/calibration.h"
#include "core/io/registration/corner_matching.h"
#include "core/io/registration/frame_geometry.h"
#include "core/io/registration/photo_io.h"
#include "core/io/registration/rectify.h"
#include "core/io/registration/report_json.h"

namespace mg {
namespace {

constexpr int kMaxFullResolution = 2048;
constexpr double kLightPower = 1500;

// What registration keeps of a photo between its stages.
struct PhotoState {
  PhotoReport* report;
  cv::Mat gray8;
  cv::Size size;
  FrameCorrespondences corners;
  FramePose pose;
  double blur_cm = 0;
  double crop_side_px = 0;  // the crop's side in this photo's pixels
};

std::string Fixed(double v, int digits = 2) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

std::string IdList(const std::vector<int>& ids) {
  std::string s;
  for (size_t i = 0; i < ids.size() && i < 8; ++i) {
    s += (i ? "," : "") + std::to_string(ids[i]);
  }
  if (ids.size() > 8) s += ",...";
  return s;
}

// Stage 1: read, detect and match; a photo without enough frame tags is
// dropped here. Unreadable files are errors.
Status DetectFrame(const std::string& file, const RegistrationOptions& o,
                   PhotoState* state) {
  MG_ASSIGN_OR_RETURN(cv::Mat photo, ReadPhoto(file));
  state->gray8 = PhotoToGray8(photo);
  state->size = photo.size();
  state->corners = MatchFrameCorners(DetectTags(state->gray8, o.detector));
  PhotoReport& r = *state->report;
  r.tags_found = int(state->corners.tag_ids.size());
  if (r.tags_found >= o.min_tags) return OkStatus();
  const auto& foreign = state->corners.foreign_ids;
  if (!foreign.empty() && int(foreign.size()) >= r.tags_found) {
    r.reason = "wrong tag ids: found tag36h11 ids " + IdList(foreign) +
               "; this frame carries ids 0..15";
  } else {
    r.reason = "tags missing: " + std::to_string(r.tags_found) + " of 16 " +
               "frame tags found, " + std::to_string(o.min_tags) + " needed";
  }
  return OkStatus();
}

std::vector<PhotoState*> Usable(std::vector<PhotoState>& states) {
  std::vector<PhotoState*> usable;
  for (PhotoState& s : states) {
    if (s.report->reason.empty()) usable.push_back(&s);
  }
  return usable;
}

// Stage 2: one camera for all photos; one photo at a time is dropped, the
// worst first, while any exceeds the reprojection limit.
StatusOr<CameraModel> Calibrate(std::vector<PhotoState>& states,
                                const RegistrationOptions& o, double unit_cm) {
  std::map<std::pair<int, int>, int> sizes;
  for (PhotoState* s : Usable(states)) ++sizes[{s->size.width, s->size.height}];
  if (sizes.empty()) return CameraModel{};
  const auto common = std::max_element(
      sizes.begin(), sizes.end(),
      [](const auto& a, const auto& b) { return a.second < b.second; });
  const cv::Size size(common->first.first, common->first.second);
  for (PhotoState* s : Usable(states)) {
    if (s->size != size) {
      s->report->reason =
          "image size " + std::to_string(s->size.width) + "x" +
          std::to_string(s->size.height) + " differs from the other photos (" +
          std::to_string(size.width) + "x" + std::to_string(size.height) + ")";
    }
  }
  while (true) {
    std::vector<PhotoState*> usable = Usable(states);
    if (usable.empty()) return CameraModel{};
    std::vector<const FrameCorrespondences*> corners;
    for (PhotoState* s : usable) corners.push_back(&s->corners);
    MG_ASSIGN_OR_RETURN(Calibration calibration,
                        CalibrateFrameCamera(corners, unit_cm, size));
    PhotoState* worst = nullptr;
    for (size_t i = 0; i < usable.size(); ++i) {
      usable[i]->pose = calibration.poses[i];
      usable[i]->report->reprojection_px = calibration.poses[i].rms_px;
      if (!worst || calibration.poses[i].rms_px > worst->pose.rms_px) {
        worst = usable[i];
      }
    }
    if (worst->pose.rms_px <= o.max_reprojection_px) {
      return calibration.camera;
    }
    worst->report->reason = "reprojection error " + Fixed(worst->pose.rms_px) +
                            " px over the " + Fixed(o.max_reprojection_px) +
                            " px limit";
  }
}

// Stage 3: camera position, highlight and blur; returns the output size.
int PoseAndScreen(std::vector<PhotoState>& states, const CameraModel& camera,
                  const RegistrationOptions& o, double unit_cm,
                  const PlaneRegion& crop) {
  for (PhotoState* s : Usable(states)) {
    PhotoReport& r = *s->report;
    const cv::Vec3d c = s->pose.CameraCentre();
    r.camera_x_cm = c[0];
    r.camera_y_cm = c[1];
    r.camera_z_cm = c[2] + o.depth_cm;  // origin on the material plane
    r.camera_distance_cm = std::sqrt(r.camera_x_cm * r.camera_x_cm +
                                     r.camera_y_cm * r.camera_y_cm +
                                     r.camera_z_cm * r.camera_z_cm);
    // Collocated flash over a plane: the mirror highlight lies right below
    // the camera.
    r.highlight_u = (c[0] + 0.5 * crop.side_cm) / crop.side_cm;
    r.highlight_v = (0.5 * crop.side_cm - c[1]) / crop.side_cm;
    r.posed = true;
    s->blur_cm =
        EstimateBlurCm(s->gray8, camera, s->pose, s->corners.tag_ids, unit_cm);
    s->crop_side_px = RegionSideInPhotoPixels(camera, s->pose, crop);
    if (r.highlight_u < 0 || r.highlight_u > 1 || r.highlight_v < 0 ||
        r.highlight_v > 1) {
      r.reason = "highlight outside the material (u=" + Fixed(r.highlight_u) +
                 ", v=" + Fixed(r.highlight_v) + "; the camera must be " +
                 "above the cut-out)";
    }
  }
  const std::vector<PhotoState*> usable = Usable(states);
  int res = o.full_resolution;
  if (res == 0 && !usable.empty()) {
    const PhotoState* sharpest =
        *std::min_element(usable.begin(), usable.end(),
                          [](const PhotoState* a, const PhotoState* b) {
                            return a->blur_cm < b->blur_cm;
                          });
    res = std::min(kMaxFullResolution,
                   std::max(16, int(std::lround(sharpest->crop_side_px))));
  }
  for (PhotoState& s : states) {
    if (!s.report->posed) continue;
    s.report->blur_px = s.blur_cm * res / crop.side_cm;
    if (s.report->reason.empty() && s.report->blur_px > o.max_blur_px) {
      s.report->reason = "blur: sigma " + Fixed(s.report->blur_px) +
                         " px at the output resolution, limit " +
                         Fixed(o.max_blur_px) + " px";
    }
  }
  return res;
}

std::string DropSummary(const std::vector<PhotoReport>& reports) {
  std::string s;
  for (const PhotoReport& r : reports) {
    s += "\n  " + r.file + ": " + (r.used ? "usable" : r.reason);
  }
  return s;
}

}  // namespace

Status ValidateRegistrationOptions(const std::vector<std::string>& files,
                                   const RegistrationOptions& o) {
  if (files.empty()) return InvalidArgumentError("no photos given");
  if (!(o.size_cm > 0) || !std::isfinite(o.size_cm)) {
    return InvalidArgumentError(
        "size: the measured frame size must be a positive number of cm");
  }
  if (!(o.depth_cm >= 0) || o.depth_cm >= o.size_cm) {
    return InvalidArgumentError(
        "depth: must be >= 0 cm and smaller than the frame size");
  }
  if (!(o.crop_fraction > 0) || o.crop_fraction > 12.0 / 18.0) {
    return InvalidArgumentError(
        "crop_fraction: must lie in (0, 2/3] (the frame's cut-out)");
  }
  if (o.full_resolution < 0 || o.full_resolution > 8192) {
    return InvalidArgumentError("full_resolution: must be 0 (auto) or 1..8192");
  }
  if (!(o.max_reprojection_px > 0) || !(o.max_blur_px > 0)) {
    return InvalidArgumentError(
        "max_reprojection_px and max_blur_px must be positive");
  }
  if (o.min_photos < 1 || o.min_tags < 4 || o.min_tags > kFrameTagCount) {
    return InvalidArgumentError(
        "min_photos must be >= 1 and min_tags in 4..16");
  }
  return OkStatus();
}

// RegisterPhotos without the exception wall.
static StatusOr<RegistrationResult> RegisterPhotosUnguarded(
    const std::vector<std::string>& files, const RegistrationOptions& options) {
  MG_RETURN_IF_ERROR(ValidateRegistrationOptions(files, options));
  const double unit_cm = options.size_cm / kFrameExtentUnits;
  PlaneRegion crop;
  crop.side_cm = options.size_cm * options.crop_fraction;
  crop.z_cm = -options.depth_cm;

  RegistrationResult result;
  result.reports.resize(files.size());
  std::vector<PhotoState> states(files.size());
  for (size_t i = 0; i < files.size(); ++i) {
    result.reports[i].file = files[i];
    states[i].report = &result.reports[i];
    MG_RETURN_IF_ERROR(DetectFrame(files[i], options, &states[i]));
    spdlog::info("register: {} — {} frame tags", files[i],
                 result.reports[i].tags_found);
  }
  MG_ASSIGN_OR_RETURN(CameraModel camera, Calibrate(states, options, unit_cm));
  const int res = PoseAndScreen(states, camera, options, unit_cm, crop);

  std::vector<PhotoState*> usable = Usable(states);
  if (int(usable.size()) < options.min_photos) {
    return FailedPreconditionError(
        "too few usable photos: " + std::to_string(usable.size()) + " of " +
        std::to_string(files.size()) + ", at least " +
        std::to_string(options.min_photos) + " needed" +
        DropSummary(result.reports));
  }
  const int64_t n = int64_t(usable.size());
  Capture& capture = result.capture;
  capture.images = torch::empty({n, 3, res, res}, torch::kFloat32);
  auto positions = torch::empty({n, 3}, torch::kFloat64);
  for (int64_t i = 0; i < n; ++i) {
    PhotoState& s = *usable[i];
    s.gray8.release();
    MG_ASSIGN_OR_RETURN(cv::Mat photo, ReadPhoto(s.report->file));
    cv::Mat rectified =
        RectifyPlane(PhotoToFloatBgr(photo), camera, s.pose, crop, res);
    cv::cvtColor(rectified, rectified, cv::COLOR_BGR2RGB);
    // [H, W, 3] -> [3, H, W]
    capture.images[i].copy_(
        torch::from_blob(rectified.data, {res, res, 3}, torch::kFloat32)
            .permute({2, 0, 1}));
    positions[i][0] = s.report->camera_x_cm;
    positions[i][1] = s.report->camera_y_cm;
    positions[i][2] = s.report->camera_z_cm;
    s.report->used = true;
    s.report->index = int(i);
    char name[16];
    std::snprintf(name, sizeof(name), "%02d.png", int(i));
    capture.names.push_back(name);
  }
  capture.lighting.camera_pos = positions;
  capture.lighting.light_pos = positions.clone();
  capture.lighting.light_power = torch::full({3}, kLightPower, torch::kFloat64);
  capture.lighting.im_size_cm = crop.side_cm;

  CameraReport& cam = result.camera;
  cam.width = camera.image_size.width;
  cam.height = camera.image_size.height;
  cam.fx = camera.k(0, 0);
  cam.fy = camera.k(1, 1);
  cam.cx = camera.k(0, 2);
  cam.cy = camera.k(1, 2);
  cam.k1 = camera.distortion.at<double>(0);
  cam.k2 = camera.distortion.at<double>(1);
  result.report_json = RegistrationReportJson(result, options);
  return result;
}

StatusOr<RegistrationResult> RegisterPhotos(
    const std::vector<std::string>& files, const RegistrationOptions& options) {
  return CatchAll("register",
                  [&] { return RegisterPhotosUnguarded(files, options); });
}

}  // namespace mg
