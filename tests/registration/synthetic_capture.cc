#include "tests/registration/synthetic_capture.h"

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

namespace mg::testing {

std::string TempDir(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::path(MG_BINARY_DIR) / "test_registration" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

SyntheticScene TestScene(uint64_t seed) {
  SyntheticScene scene;
  scene.size_cm = 17;
  scene.depth_cm = 0.3;
  scene.material = MakeMaterialTexture(512, seed);
  scene.camera.focal_px = 1000;
  scene.camera.cx = 607;
  scene.camera.cy = 444;
  scene.camera.k1 = -0.06;
  scene.camera.k2 = 0.03;
  scene.supersample = 1;
  return scene;
}

std::vector<SyntheticView> PatternViews(int count) {
  std::vector<SyntheticView> views;
  for (int k = 0; k < count; ++k) {
    const int row = (k % 9) / 3, col = (k % 9) % 3;
    SyntheticView v;
    v.camera_cm = cv::Vec3d(3.0 * (col - 1), 3.0 * (1 - row), 27 + (k % 3));
    // Aimed a little past the centre: hand-held photos tilt.
    v.target_cm = cv::Vec3d(-0.6 * (col - 1), -0.6 * (1 - row), 0);
    v.roll_deg = 8.0 * ((k % 5) - 2);
    v.blur_px = 0.7;
    v.noise = 0.01;
    v.vignetting = 0.25;
    v.highlight = 0.4;
    views.push_back(v);
  }
  return views;
}

std::string WritePhoto(const std::string& dir, const std::string& name,
                       const SyntheticScene& scene, const SyntheticView& view) {
  cv::Mat photo8;
  RenderSyntheticPhoto(scene, view).convertTo(photo8, CV_8U, 255.0);
  const std::string path = dir + "/" + name;
  cv::imwrite(path, photo8);
  return path;
}

RegistrationOptions OptionsFor(const SyntheticScene& scene) {
  RegistrationOptions options;
  options.size_cm = scene.size_cm;
  options.depth_cm = scene.depth_cm;
  return options;
}

}  // namespace mg::testing
