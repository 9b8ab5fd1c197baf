// Registration benchmarks on synthetic photos of the frame:
//  - tag detection per photo, both detectors, 1200 x 900 and 12 MP, with
//    the corner error against the true projection as a counter;
//  - the whole RegisterPhotos per photo at 12 MP;
//  - camera-position and corner accuracy against sensor noise.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/io/registration/corner_matching.h"
#include "core/io/registration/photo_io.h"
#include "core/io/registration/register.h"
#include "core/io/registration/synthetic_photo.h"

namespace mg {
namespace {

// A camera of `width` x 3/4 width, phone-like field of view (26 mm equiv).
SyntheticScene BenchScene(int width) {
  SyntheticScene scene;
  scene.size_cm = 17;
  scene.material = MakeMaterialTexture(1024, 7);
  // Antialiased at 1200 px; at 12 MP the pixels are fine enough already.
  scene.supersample = width <= 2000 ? 2 : 1;
  scene.camera.width = width;
  scene.camera.height = width * 3 / 4;
  scene.camera.focal_px = 1000.0 * width / 1200;
  scene.camera.cx = 0.505 * width;
  scene.camera.cy = 0.495 * scene.camera.height;
  scene.camera.k1 = -0.05;
  scene.camera.k2 = 0.02;
  return scene;
}

std::string BenchDir(const std::string& name) {
  const auto dir =
      std::filesystem::temp_directory_path() / "mg_gbench_register" / name;
  std::filesystem::create_directories(dir);
  return dir.string();
}

cv::Mat Gray8(const cv::Mat& photo) {
  cv::Mat photo8;
  photo.convertTo(photo8, CV_8U, 255.0);
  return PhotoToGray8(photo8);
}

double CornerRmsPx(const SyntheticScene& scene, const SyntheticView& view,
                   const FrameCorrespondences& match) {
  std::vector<cv::Point3f> world;
  for (const cv::Point3f& p : match.frame_units) {
    world.push_back(p * float(scene.size_cm / 18));
  }
  const auto truth = ProjectToPhoto(world, SyntheticCameraModel(scene.camera),
                                    SyntheticPose(scene, view));
  double sum2 = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    const double e = cv::norm(truth[i] - match.image_px[i]);
    sum2 += e * e;
  }
  return truth.empty() ? -1 : std::sqrt(sum2 / truth.size());
}

// Args: detector (0 apriltag, 1 aruco), photo width.
void BM_DetectTags(benchmark::State& state) {
  const auto kind = state.range(0) == 0 ? TagDetectorKind::kAprilTag
                                        : TagDetectorKind::kAruco;
  const SyntheticScene scene = BenchScene(int(state.range(1)));
  const SyntheticView view = PatternView(2, 0.8, 0.01, 0.25);
  const cv::Mat gray = Gray8(RenderSyntheticPhoto(scene, view));
  FrameCorrespondences match;
  for (auto _ : state) {
    match = MatchFrameCorners(DetectTags(gray, kind));
    benchmark::DoNotOptimize(match.image_px.data());
  }
  state.SetLabel(TagDetectorName(kind));
  state.counters["tags"] = double(match.tag_ids.size());
  state.counters["corner_rms_px"] = CornerRmsPx(scene, view, match);
}
BENCHMARK(BM_DetectTags)
    ->ArgsProduct({{0, 1}, {1200, 4000}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

// Whole registration of 3 photos at 12 MP (4000 x 3000 JPEG); the counter
// is seconds per photo.
void BM_RegisterPhotos12MP(benchmark::State& state) {
  const SyntheticScene scene = BenchScene(4000);
  const std::string dir = BenchDir("12mp");
  std::vector<std::string> files;
  for (int k = 0; k < 3; ++k) {
    cv::Mat photo8;
    RenderSyntheticPhoto(scene, PatternView(3 * k + 1, 0.8, 0.01, 0.25))
        .convertTo(photo8, CV_8U, 255.0);
    files.push_back(dir + "/" + std::to_string(k) + ".jpg");
    cv::imwrite(files.back(), photo8, {cv::IMWRITE_JPEG_QUALITY, 92});
  }
  RegistrationOptions options;
  options.size_cm = scene.size_cm;
  int64_t resolution = 0;
  for (auto _ : state) {
    auto result = RegisterPhotos(files, options);
    if (!result.ok()) {
      state.SkipWithError(result.status().ToString().c_str());
      return;
    }
    resolution = result->capture.resolution();
  }
  state.counters["resolution"] = double(resolution);
  state.counters["s_per_photo"] = benchmark::Counter(
      double(files.size()), benchmark::Counter::kIsIterationInvariantRate |
                                benchmark::Counter::kInvert);
}
BENCHMARK(BM_RegisterPhotos12MP)->Unit(benchmark::kSecond)->Iterations(1);

// Arg: noise sigma in 1/1000 of full scale; 6 photos at 1200 x 900.
// Counters: worst camera-position error in % of the camera distance and
// the mean reprojection error.
void BM_AccuracyVsNoise(benchmark::State& state) {
  const double noise = state.range(0) / 1000.0;
  const SyntheticScene scene = BenchScene(1200);
  const std::string dir = BenchDir("noise" + std::to_string(state.range(0)));
  std::vector<std::string> files;
  std::vector<SyntheticView> views;
  for (int k = 0; k < 6; ++k) {
    views.push_back(PatternView(k, 0.8, noise, 0.25));
    cv::Mat photo8;
    RenderSyntheticPhoto(scene, views.back()).convertTo(photo8, CV_8U, 255.0);
    files.push_back(dir + "/" + std::to_string(k) + ".png");
    cv::imwrite(files.back(), photo8);
  }
  RegistrationOptions options;
  options.size_cm = scene.size_cm;
  double worst_pct = 0, reprojection = 0;
  for (auto _ : state) {
    auto result = RegisterPhotos(files, options);
    if (!result.ok()) {
      state.SkipWithError(result.status().ToString().c_str());
      return;
    }
    worst_pct = 0;
    reprojection = 0;
    for (const PhotoReport& r : result->reports) {
      const cv::Vec3d truth = views[&r - result->reports.data()].camera_cm;
      const cv::Vec3d got(r.camera_x_cm, r.camera_y_cm, r.camera_z_cm);
      worst_pct =
          std::max(worst_pct, 100 * cv::norm(got - truth) / cv::norm(truth));
      reprojection += r.reprojection_px / result->reports.size();
    }
  }
  state.counters["pos_err_pct"] = worst_pct;
  state.counters["reproj_px"] = reprojection;
}
BENCHMARK(BM_AccuracyVsNoise)
    ->Arg(0)
    ->Arg(10)
    ->Arg(20)
    ->Arg(40)
    ->Arg(80)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
}  // namespace mg

BENCHMARK_MAIN();
