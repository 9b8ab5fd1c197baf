#include "core/io/relit_preview.h"

#include <torch/torch.h>

#include <algorithm>
#include <filesystem>

#include "core/engine/flash_renderer.h"
#include "core/engine/studio_environment.h"
#include "core/io/image_io.h"
#include "core/io/video_writer.h"

namespace mg {

namespace {
constexpr double kTurnSeconds = 4;
}  // namespace

double TurntableFps(int frames) { return std::max(1.0, frames / kTurnSeconds); }

std::vector<torch::Tensor> RenderTurntable(const IblRenderer& renderer,
                                           const torch::Tensor& maps,
                                           int frames) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> out;
  for (int i = 0; i < frames; ++i) {
    const double degrees = 360.0 * i / frames;
    out.push_back(GammaEncode(renderer.RenderLinear(maps, degrees)).cpu());
  }
  return out;
}

Status WriteRelitPreview(const torch::Tensor& maps, const std::string& dir,
                         int turntable_frames, int64_t resolution) {
  const auto options =
      torch::TensorOptions().dtype(torch::kFloat32).device(maps.device());
  MG_ASSIGN_OR_RETURN(EnvironmentMap env, EnvironmentMap::FromRadiance(
                                              StudioEnvironment(), options));
  IblOptions ibl;
  ibl.resolution = resolution;
  const IblRenderer renderer(&env, ibl, options);
  const auto still = RenderTurntable(renderer, maps, 1);
  MG_RETURN_IF_ERROR(WritePng(
      (std::filesystem::path(dir) / "preview.png").string(), still[0]));
  if (turntable_frames <= 0) return OkStatus();
  const auto frames = RenderTurntable(renderer, maps, turntable_frames);
  return WriteVideo(frames, (std::filesystem::path(dir) / "turntable").string(),
                    TurntableFps(turntable_frames))
      .status();
}

}  // namespace mg
