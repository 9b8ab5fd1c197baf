#include "core/io/registration/synthetic_photo.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/io/registration/frame_geometry.h"

namespace mg {
namespace {

constexpr double kPrintPxPerUnit = 64;
constexpr double kTablePaper = 0.15;  // what lies around the sheet

// Texture pixel coordinates of the material point (x, y) cm.
cv::Point2f MaterialPixel(const SyntheticScene& scene, double x, double y) {
  const double side = 2 * kFrameCutoutHalfUnits * scene.size_cm / 18.0;
  const double n = scene.material.cols;
  return cv::Point2f(float((x / side + 0.5) * n - 0.5),
                     float((0.5 - y / side) * n - 0.5));
}

cv::Matx33d WorldToCamera(const SyntheticView& view, const cv::Vec3d& centre,
                          const cv::Vec3d& target) {
  const cv::Vec3d z = cv::normalize(target - centre);
  const cv::Vec3d up(0, 1, 0);
  cv::Vec3d y = cv::normalize(-up + up.dot(z) * z);
  cv::Vec3d x = y.cross(z);
  const double a = view.roll_deg * CV_PI / 180;
  const cv::Vec3d xr = std::cos(a) * x + std::sin(a) * y;
  const cv::Vec3d yr = -std::sin(a) * x + std::cos(a) * y;
  return cv::Matx33d(xr[0], xr[1], xr[2], yr[0], yr[1], yr[2], z[0], z[1],
                     z[2]);
}

}  // namespace

SyntheticView PatternView(int k, double blur_px, double noise,
                          double vignetting) {
  const int row = (k % 9) / 3, col = (k % 9) % 3;
  SyntheticView v;
  v.camera_cm = cv::Vec3d(3.0 * (col - 1), 3.0 * (1 - row), 27 + (k % 3));
  // Aimed a little past the centre: hand-held photos tilt.
  v.target_cm = cv::Vec3d(-0.6 * (col - 1), -0.6 * (1 - row), 0);
  v.roll_deg = 8.0 * ((k % 5) - 2);
  v.blur_px = blur_px;
  v.noise = noise;
  v.vignetting = vignetting;
  return v;
}

cv::Mat MakeMaterialTexture(int size, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat texture(size, size, CV_32FC3, cv::Scalar::all(0));
  // Octaves of blurred noise: blobs and fine grain for every scale.
  for (double sigma : {size / 24.0, size / 96.0, 1.5}) {
    cv::Mat noise(size, size, CV_32FC3);
    rng.fill(noise, cv::RNG::NORMAL, 0, 1);
    cv::GaussianBlur(noise, noise, cv::Size(), sigma, sigma,
                     cv::BORDER_REFLECT);
    cv::Scalar mean, stddev;
    cv::meanStdDev(noise, mean, stddev);
    for (int c = 0; c < 3; ++c) stddev[c] = 0.09 / std::max(stddev[c], 1e-9);
    texture += noise.mul(cv::Mat(size, size, CV_32FC3, stddev));
  }
  texture += cv::Scalar(0.45, 0.5, 0.55);
  cv::min(cv::max(texture, 0.1), 0.9, texture);
  return texture;
}

CameraModel SyntheticCameraModel(const SyntheticCamera& camera) {
  CameraModel model;
  model.k = cv::Matx33d(camera.focal_px, 0, camera.cx, 0, camera.focal_px,
                        camera.cy, 0, 0, 1);
  model.distortion = (cv::Mat_<double>(1, 5) << camera.k1, camera.k2, 0, 0, 0);
  model.image_size = cv::Size(camera.width, camera.height);
  return model;
}

FramePose SyntheticPose(const SyntheticScene& scene,
                        const SyntheticView& view) {
  // Marker frame: the capture world frame raised by depth.
  const cv::Vec3d lift(0, 0, scene.depth_cm);
  const cv::Vec3d centre = view.camera_cm - lift;
  const cv::Matx33d r = WorldToCamera(view, centre, view.target_cm - lift);
  FramePose pose;
  cv::Rodrigues(r, pose.rvec);
  pose.tvec = -(r * centre);
  return pose;
}

cv::Mat RenderSyntheticPhoto(const SyntheticScene& scene,
                             const SyntheticView& view) {
  const SyntheticCamera& cam = scene.camera;
  const int ss = std::max(1, scene.supersample);
  const int w = cam.width * ss, h = cam.height * ss;
  // Undistorted normalised rays on a coarse grid of photo pixels,
  // interpolated per supersample: distortion is smooth at this scale.
  constexpr int kGrid = 4;
  const int gw = cam.width / kGrid + 2, gh = cam.height / kGrid + 2;
  std::vector<cv::Point2f> grid_px;
  for (int gi = 0; gi < gh; ++gi) {
    for (int gj = 0; gj < gw; ++gj) {
      grid_px.emplace_back(float(gj * kGrid), float(gi * kGrid));
    }
  }
  const CameraModel model = SyntheticCameraModel(cam);
  std::vector<cv::Point2f> grid_rays;
  cv::undistortPoints(grid_px, grid_rays, model.k, model.distortion,
                      cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT, 20, 0));
  const auto ray_at = [&](double x, double y) {
    const double gx = std::clamp(x / kGrid, 0.0, gw - 1.001);
    const double gy = std::clamp(y / kGrid, 0.0, gh - 1.001);
    const int x0 = int(gx), y0 = int(gy);
    const double fx = gx - x0, fy = gy - y0;
    const cv::Point2f* row0 = &grid_rays[size_t(y0) * gw + x0];
    const cv::Point2f* row1 = row0 + gw;
    const cv::Point2d top =
        cv::Point2d(row0[0]) * (1 - fx) + cv::Point2d(row0[1]) * fx;
    const cv::Point2d bottom =
        cv::Point2d(row1[0]) * (1 - fx) + cv::Point2d(row1[1]) * fx;
    return top * (1 - fy) + bottom * fy;
  };
  const FramePose pose = SyntheticPose(scene, view);
  cv::Matx33d r;
  cv::Rodrigues(pose.rvec, r);
  const cv::Matx33d rt = r.t();
  const cv::Vec3d c = view.camera_cm - cv::Vec3d(0, 0, scene.depth_cm);

  const double unit = scene.size_cm / 18.0;
  const double hole = kFrameCutoutHalfUnits * unit;
  const double print_half = kFrameSheetUnits / 2 * unit;
  const double print_px_per_cm = kPrintPxPerUnit / unit;
  cv::Mat print_map(h, w, CV_32FC2), material_map(h, w, CV_32FC2);
  cv::Mat on_material(h, w, CV_8U), shading(h, w, CV_32F), gloss(h, w, CV_32F);
  const double ref_dist2 = c.dot(c);
  for (int i = 0; i < h; ++i) {
    for (int j = 0; j < w; ++j) {
      const cv::Point2d ray =
          ray_at((j + 0.5) / ss - 0.5, (i + 0.5) / ss - 0.5);
      const cv::Vec3d d = rt * cv::Vec3d(ray.x, ray.y, 1.0);
      cv::Vec3d p = c + (-c[2] / d[2]) * d;  // marker plane
      const bool material = std::abs(p[0]) < hole && std::abs(p[1]) < hole;
      if (material) p = c + ((-scene.depth_cm - c[2]) / d[2]) * d;
      on_material.at<uint8_t>(i, j) = material;
      print_map.at<cv::Point2f>(i, j) =
          cv::Point2f(float((p[0] + print_half) * print_px_per_cm - 0.5),
                      float((print_half - p[1]) * print_px_per_cm - 0.5));
      material_map.at<cv::Point2f>(i, j) = MaterialPixel(scene, p[0], p[1]);
      // Flash at the camera: cosine over squared distance, and a glossy
      // lobe peaking where the surface mirrors the flash.
      const cv::Vec3d to_cam = c - p;
      const double dist2 = to_cam.dot(to_cam);
      const double cos_n = to_cam[2] / std::sqrt(dist2);
      shading.at<float>(i, j) = float(cos_n * ref_dist2 / dist2);
      gloss.at<float>(i, j) =
          float(view.highlight * std::exp(-(1 - cos_n) / 0.004));
    }
  }
  cv::Mat print;
  RenderFramePrint(kPrintPxPerUnit, scene.first_tag_id)
      .convertTo(print, CV_32F, 1.0 / 255);
  for (int k : scene.hidden_tags) {
    const cv::Point2d t = FrameTagCentreUnits(k);
    const double half = 1.25 * kPrintPxPerUnit;
    const cv::Point2d at((t.x + kFrameSheetUnits / 2) * kPrintPxPerUnit,
                         (kFrameSheetUnits / 2 - t.y) * kPrintPxPerUnit);
    print(cv::Rect(int(at.x - half), int(at.y - half), int(2 * half),
                   int(2 * half)))
        .setTo(1.0);
  }
  cv::Mat print_bgr, seen_print, seen_material;
  cv::cvtColor(print, print_bgr, cv::COLOR_GRAY2BGR);
  cv::remap(print_bgr, seen_print, print_map, cv::noArray(), cv::INTER_LINEAR,
            cv::BORDER_CONSTANT, cv::Scalar::all(kTablePaper));
  cv::remap(scene.material, seen_material, material_map, cv::noArray(),
            cv::INTER_LINEAR, cv::BORDER_REFLECT);
  seen_material.copyTo(seen_print, on_material);
  cv::Mat gloss_bgr, shading_bgr;
  cv::cvtColor(gloss, gloss_bgr, cv::COLOR_GRAY2BGR);
  gloss_bgr.setTo(0, ~on_material);
  cv::cvtColor(shading, shading_bgr, cv::COLOR_GRAY2BGR);
  cv::Mat photo = seen_print.mul(shading_bgr) + gloss_bgr;
  if (ss > 1) {
    cv::resize(photo, photo, cv::Size(cam.width, cam.height), 0, 0,
               cv::INTER_AREA);
  }
  if (view.vignetting > 0) {
    const double r_max2 = 0.25 * (double(cam.width) * cam.width +
                                  double(cam.height) * cam.height);
    for (int i = 0; i < cam.height; ++i) {
      for (int j = 0; j < cam.width; ++j) {
        const double dx = j - cam.cx, dy = i - cam.cy;
        const float gain =
            float(1 - view.vignetting * (dx * dx + dy * dy) / r_max2);
        photo.at<cv::Vec3f>(i, j) *= gain;
      }
    }
  }
  if (view.blur_px > 0) {
    cv::GaussianBlur(photo, photo, cv::Size(), view.blur_px, view.blur_px,
                     cv::BORDER_REPLICATE);
  }
  if (view.noise > 0) {
    cv::Mat noise(photo.size(), CV_32FC3);
    cv::RNG rng(uint64_t(view.camera_cm[0] * 1000 + view.camera_cm[1] * 7 +
                         view.noise * 1e6));
    rng.fill(noise, cv::RNG::NORMAL, 0, view.noise);
    photo += noise;
  }
  cv::min(cv::max(photo, 0.0), 1.0, photo);
  return photo;
}

cv::Mat SyntheticMaterialCrop(const SyntheticScene& scene, double crop_fraction,
                              int res) {
  const double side = scene.size_cm * crop_fraction;
  cv::Mat map(res, res, CV_32FC2);
  for (int i = 0; i < res; ++i) {
    for (int j = 0; j < res; ++j) {
      const double x = ((j + 0.5) / res - 0.5) * side;
      const double y = -((i + 0.5) / res - 0.5) * side;
      map.at<cv::Point2f>(i, j) = MaterialPixel(scene, x, y);
    }
  }
  cv::Mat crop;
  cv::remap(scene.material, crop, map, cv::noArray(), cv::INTER_LINEAR,
            cv::BORDER_REFLECT);
  return crop;
}

}  // namespace mg
