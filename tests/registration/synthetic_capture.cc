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
    views.push_back(PatternView(k, 0.7, 0.01, 0.25));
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
