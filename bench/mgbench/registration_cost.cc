#include "bench/mgbench/registration_cost.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "core/engine/json_writer.h"
#include "core/io/capture_io.h"
#include "core/io/registration/register.h"
#include "core/io/registration/synthetic_photo.h"

namespace mg::bench {

StatusOr<std::string> MeasureRegistration(const std::string& work_dir) {
  namespace fs = std::filesystem;
  fs::create_directories(work_dir + "/photos");
  SyntheticScene scene;
  scene.size_cm = 17;
  scene.material = MakeMaterialTexture(512, 7);
  scene.supersample = 1;
  std::vector<std::string> files;
  try {
    for (int k = 0; k < 7; ++k) {
      const SyntheticView v = PatternView(k, 0.8, 0.01, 0);
      cv::Mat photo8;
      RenderSyntheticPhoto(scene, v).convertTo(photo8, CV_8U, 255.0);
      files.push_back(work_dir + "/photos/" + std::to_string(k) + ".png");
      cv::imwrite(files.back(), photo8);
    }
  } catch (const cv::Exception& e) {
    return InternalError(std::string("synthetic photos: ") + e.what());
  }
  RegistrationOptions options;
  options.size_cm = scene.size_cm;
  const auto t0 = std::chrono::steady_clock::now();
  MG_ASSIGN_OR_RETURN(auto result, RegisterPhotos(files, options));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  const std::string registered = work_dir + "/registered";
  MG_RETURN_IF_ERROR(WriteCapture(result.capture, registered));
  const bool skip = IsRegisteredCapture(registered);
  std::printf(
      "    registration of 7 photos 1200x900: %.2f s; registered "
      "folder recognised: %s\n",
      seconds, skip ? "yes" : "no");
  JsonObject j;
  j.Add("skip", "registration")
      .Add("scene", "synthetic frame photos")
      .Add("photos", static_cast<int>(files.size()))
      .Add("photo_size", "1200x900")
      .Add("registration_seconds", seconds)
      .Add("registered_resolution",
           static_cast<int64_t>(result.capture.resolution()))
      .Add("recognised_as_registered", skip)
      .Add("note",
           "the skip reuses the registered capture unchanged: it saves the "
           "registration time and costs no error");
  return j.str();
}

}  // namespace mg::bench
