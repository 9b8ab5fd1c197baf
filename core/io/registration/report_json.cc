#include "core/io/registration/report_json.h"

#include <nlohmann/json.hpp>

namespace mg {

std::string RegistrationReportJson(const RegistrationResult& result,
                                   const RegistrationOptions& options) {
  nlohmann::json photos = nlohmann::json::array();
  for (const PhotoReport& r : result.reports) {
    nlohmann::json p = {{"file", r.file},
                        {"used", r.used},
                        {"tags_found", r.tags_found},
                        {"reprojection_px", r.reprojection_px}};
    if (r.used) {
      p["index"] = r.index;
    } else {
      p["reason"] = r.reason;
    }
    if (r.posed) {
      p["camera_distance_cm"] = r.camera_distance_cm;
      p["camera_pos_cm"] = {r.camera_x_cm, r.camera_y_cm, r.camera_z_cm};
      p["highlight"] = {{"u", r.highlight_u}, {"v", r.highlight_v}};
      p["blur_px"] = r.blur_px;
    }
    photos.push_back(p);
  }
  const CameraReport& c = result.camera;
  nlohmann::json report = {
      {"size_cm", options.size_cm},
      {"depth_cm", options.depth_cm},
      {"im_size_cm", result.capture.lighting.im_size_cm},
      {"resolution",
       result.capture.images.defined() ? result.capture.resolution() : 0},
      {"detector", TagDetectorName(options.detector)},
      {"limits",
       {{"max_reprojection_px", options.max_reprojection_px},
        {"max_blur_px", options.max_blur_px},
        {"min_tags", options.min_tags},
        {"min_photos", options.min_photos}}},
      {"camera",
       {{"width", c.width},
        {"height", c.height},
        {"fx", c.fx},
        {"fy", c.fy},
        {"cx", c.cx},
        {"cy", c.cy},
        {"k1", c.k1},
        {"k2", c.k2}}},
      {"photos", photos}};
  return report.dump(2) + "\n";
}

}  // namespace mg
