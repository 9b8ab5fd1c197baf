#include "tools/mgrender/relight.h"

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "core/engine/device.h"
#include "core/engine/flash_renderer.h"
#include "core/io/cv_tensor.h"
#include "core/io/environment_io.h"
#include "core/io/hdr_image_io.h"
#include "core/io/image_io.h"
#include "core/io/mosaic.h"
#include "core/io/relit_preview.h"
#include "core/io/video_writer.h"

namespace mg {

namespace {

namespace fs = std::filesystem;

// Contact-sheet cells are at most this many pixels wide.
constexpr int64_t kSheetCell = 256;

// One frame as the format asks: gamma-encoded PNG, or linear EXR.
Status WriteStill(const fs::path& stem, const torch::Tensor& linear,
                  const std::string& format) {
  if (format == "exr") {
    return WriteHdrImage(stem.string() + ".exr", linear);
  }
  return WritePng(stem.string() + ".png", GammaEncode(linear),
                  format == "png16" ? PngDepth::k16 : PngDepth::k8);
}

Status WriteContactSheet(const std::vector<torch::Tensor>& frames,
                         const fs::path& path) {
  auto stack = torch::stack(frames);
  if (stack.size(-1) > kSheetCell) {
    stack = torch::nn::functional::interpolate(
        stack, torch::nn::functional::InterpolateFuncOptions()
                   .size(std::vector<int64_t>{kSheetCell, kSheetCell})
                   .mode(torch::kArea));
  }
  const auto cols = static_cast<int64_t>(std::ceil(std::sqrt(frames.size())));
  const cv::Mat sheet = IntTensorToMat(Quantize8(Mosaic(stack, cols)), CV_8U);
  if (!cv::imwrite(path.string(), sheet)) {
    return InvalidArgumentError("could not write " + path.string());
  }
  return OkStatus();
}

Status CreateDir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    return InvalidArgumentError("cannot create " + dir.string() + ": " +
                                ec.message());
  }
  return OkStatus();
}

}  // namespace

Status RunRelight(const torch::Tensor& maps, const RelightOptions& o) {
  MG_ASSIGN_OR_RETURN(torch::Tensor radiance,
                      LoadEnvironmentRadiance(o.envmap));
  MG_ASSIGN_OR_RETURN(torch::Device device, ParseDevice(o.device));
  const auto options =
      torch::TensorOptions().dtype(torch::kFloat32).device(device);
  MG_ASSIGN_OR_RETURN(EnvironmentMap env,
                      EnvironmentMap::FromRadiance(radiance, options));
  MG_RETURN_IF_ERROR(CreateDir(o.out));
  torch::NoGradGuard no_grad;
  const IblRenderer renderer(&env, o.ibl, options);
  const auto device_maps = maps.to(options);
  const double exposure = std::exp2(o.exposure_stops);
  const fs::path out(o.out);
  const auto start = std::chrono::steady_clock::now();
  if (o.turntable <= 0) {
    auto linear = renderer.RenderLinear(device_maps, o.rotation_deg) * exposure;
    MG_RETURN_IF_ERROR(WriteStill(out / "relit", linear.cpu(), o.format));
    std::printf("rendered a %lld^2 still into %s\n",
                static_cast<long long>(o.ibl.resolution), o.out.c_str());
    return OkStatus();
  }
  MG_RETURN_IF_ERROR(CreateDir(out / "turntable"));
  std::vector<torch::Tensor> frames;
  for (int i = 0; i < o.turntable; ++i) {
    const double degrees = 360.0 * i / o.turntable;
    auto linear =
        (renderer.RenderLinear(device_maps, degrees) * exposure).cpu();
    char name[32];
    std::snprintf(name, sizeof(name), "%03d", i);
    MG_RETURN_IF_ERROR(WriteStill(out / "turntable" / name, linear, o.format));
    frames.push_back(GammaEncode(linear));
    MG_RETURN_IF_ERROR(
        WritePng((out / ("turntable_" + std::string(name) + ".png")).string(),
                 frames.back()));
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  MG_RETURN_IF_ERROR(WriteContactSheet(frames, out / "contact_sheet.jpg"));
  MG_ASSIGN_OR_RETURN(std::string video,
                      WriteVideo(frames, (out / "turntable").string(),
                                 TurntableFps(o.turntable)));
  std::printf(
      "rendered %d frames at %lld^2 in %.2f s (%.2f s/frame) into %s; "
      "video %s\n",
      o.turntable, static_cast<long long>(o.ibl.resolution), seconds,
      seconds / o.turntable, o.out.c_str(), video.c_str());
  return OkStatus();
}

}  // namespace mg
