// mgregister PHOTO... --size CM [--depth CM] --out DIR
// Hand-held flash photos of the marker frame -> a registered capture folder
// (NN.png, camera_pos.txt, light_pos.txt, image_size.txt, light_power.txt)
// plus report.json with one diagnostic entry per photo.
#include <torch/torch.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include "core/io/capture_io.h"
#include "core/io/registration/register.h"
#include "core/io/registration/report_json.h"
#include "generated/version.h"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  CLI::App app{
      "Registers hand-held flash photos of the AprilTag frame into a "
      "calibrated, rectified capture (see docs/capture-guide.md)."};
  std::vector<std::string> photos;
  std::string out_dir, detector = "apriltag";
  mg::RegistrationOptions options;
  bool png16 = false;
  int threads = int(std::max(1u, std::thread::hardware_concurrency()));
  app.add_option("photos", photos, "photos of the frame (PNG or JPEG)")
      ->required();
  app.add_option("--size", options.size_cm,
                 "measured outer extent of the marker ring, cm")
      ->required()
      ->check(CLI::PositiveNumber);
  app.add_option("--depth", options.depth_cm,
                 "material plane below the marker plane, cm")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--out", out_dir, "output capture folder")->required();
  app.add_option("--resolution", options.full_resolution,
                 "rectified side in pixels (0: the crop's size in the "
                 "sharpest photo, at most 2048)")
      ->capture_default_str();
  app.add_option("--crop-fraction", options.crop_fraction,
                 "crop side / frame size")
      ->capture_default_str();
  app.add_option("--max-reprojection", options.max_reprojection_px,
                 "drop photos above this RMS reprojection error, px")
      ->capture_default_str();
  app.add_option("--max-blur", options.max_blur_px,
                 "drop photos blurred beyond this sigma at the output "
                 "resolution, px")
      ->capture_default_str();
  app.add_option("--min-photos", options.min_photos,
                 "fail when fewer usable photos remain")
      ->capture_default_str();
  app.add_option("--min-tags", options.min_tags,
                 "frame tags a photo must show (of 16)")
      ->capture_default_str();
  app.add_option("--detector", detector, "tag detector")
      ->check(CLI::IsMember({"apriltag", "aruco"}))
      ->capture_default_str();
  app.add_flag("--png16", png16, "write 16-bit PNG photos");
  app.add_option("--threads", threads, "LibTorch threads")
      ->capture_default_str();
  app.set_version_flag("--version", std::string("mgregister ") + mg::kVersion);
  CLI11_PARSE(app, argc, argv);
  torch::set_num_threads(std::max(1, threads));
  options.detector = detector == "aruco" ? mg::TagDetectorKind::kAruco
                                         : mg::TagDetectorKind::kAprilTag;

  if (photos.size() == 1 && fs::is_directory(photos[0]) &&
      mg::IsRegisteredCapture(photos[0])) {
    std::cout << photos[0]
              << " is already a registered capture; nothing to register\n";
    return 0;
  }
  auto result = mg::RegisterPhotos(photos, options);
  if (!result.ok()) {
    std::cerr << "mgregister: " << result.status().ToString() << "\n";
    return 1;
  }
  const mg::Status written = mg::WriteCapture(result->capture, out_dir, png16);
  if (!written.ok()) {
    std::cerr << "mgregister: " << written.ToString() << "\n";
    return 1;
  }
  const fs::path report_path = fs::path(out_dir) / mg::kRegistrationReportFile;
  std::ofstream report(report_path);
  report << result->report_json;
  if (!report) {
    std::cerr << "mgregister: cannot write " << report_path << "\n";
    return 1;
  }
  int used = 0;
  for (const mg::PhotoReport& r : result->reports) {
    if (r.used) {
      ++used;
    } else {
      std::cout << "dropped " << r.file << ": " << r.reason << "\n";
    }
  }
  std::cout << "registered " << used << " of " << photos.size() << " photos at "
            << result->capture.resolution() << " px, "
            << result->capture.lighting.im_size_cm << " cm -> " << out_dir
            << "\n";
  return 0;
}
