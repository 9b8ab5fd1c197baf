// mgrender: renders a map set under a capture's flash lights (or a preset)
// and writes gamma-encoded NN.png renders plus an all.png mosaic; with
// --envmap, relit stills or a turntable under an environment map instead
// (relight.h).
#include <torch/torch.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "core/engine/capture.h"
#include "core/engine/device.h"
#include "core/engine/flash_renderer.h"
#include "core/engine/threads.h"
#include "core/io/capture_io.h"
#include "core/io/map_io.h"
#include "generated/version.h"
#include "tools/mgrender/presets.h"
#include "tools/mgrender/relight.h"

namespace {

struct Options {
  std::string maps;
  std::string capture;
  std::string out;
  std::string format = "png8";
  std::string preset;
  std::string dtype = "float64";
  double im_size_cm = 0;
  double height_cm = 0;
  double light_power = 0;
  int threads = 0;
  mg::RelightOptions relight;
  std::vector<double> point_light;  // x,y,z cm
};

mg::StatusOr<torch::Tensor> LoadMaps(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) {
    return mg::ReadMapPngs(path);  // [1,9,H,W], as read (no clamp)
  }
  MG_ASSIGN_OR_RETURN(torch::Tensor maps, mg::ReadMapsFloat(path));
  if (maps.dim() == 3) maps = maps.unsqueeze(0);
  if (maps.dim() != 4 || maps.size(0) != 1 || maps.size(1) != 9 ||
      maps.size(2) != maps.size(3)) {
    return mg::InvalidArgumentError(path + ": expected square maps [1,9,H,H]");
  }
  return maps;
}

mg::StatusOr<mg::Lighting> ChooseLighting(const Options& o) {
  if (o.preset.empty()) {
    if (o.capture.empty()) {
      return mg::InvalidArgumentError("give --capture DIR or --preset NAME");
    }
    return mg::LoadLighting(o.capture);
  }
  mg::PresetParams params;
  torch::Tensor capture_power;  // [3]
  if (!o.capture.empty()) {     // the capture sets scale, height and power
    MG_ASSIGN_OR_RETURN(mg::Lighting base, mg::LoadLighting(o.capture));
    params.im_size_cm = base.im_size_cm;
    params.height_cm = base.camera_pos.select(1, 2).mean().item<double>();
    capture_power = base.light_power;
  }
  if (o.im_size_cm > 0) params.im_size_cm = o.im_size_cm;
  if (o.height_cm > 0) params.height_cm = o.height_cm;
  if (o.light_power > 0) params.light_power = o.light_power;
  MG_ASSIGN_OR_RETURN(mg::Lighting lighting,
                      mg::PresetLighting(o.preset, params));
  if (capture_power.defined() && o.light_power <= 0) {
    lighting.light_power = capture_power;
  }
  return lighting;
}

mg::Status Relight(const Options& o, const torch::Tensor& maps) {
  if (!o.capture.empty() || !o.preset.empty()) {
    return mg::InvalidArgumentError(
        "--envmap renders without flashes; drop --capture and --preset");
  }
  mg::RelightOptions r = o.relight;
  r.out = o.out;
  r.format = o.format;
  if (o.im_size_cm > 0) r.ibl.map_size_cm = o.im_size_cm;
  if (!o.point_light.empty()) {
    r.ibl.point_light = true;
    const double power = o.light_power > 0 ? o.light_power : 1500;
    for (int k = 0; k < 3; ++k) {
      r.ibl.light.position_cm[k] = o.point_light[k];
      r.ibl.light.power[k] = power;
    }
  }
  if (r.ibl.resolution % 2 != 0) {
    return mg::InvalidArgumentError("--resolution must be even (video)");
  }
  return mg::RunRelight(maps, r);
}

mg::Status Run(const Options& o) {
  MG_ASSIGN_OR_RETURN(torch::Tensor maps, LoadMaps(o.maps));
  if (!o.relight.envmap.empty()) return Relight(o, maps);
  if (o.format == "exr") {
    return mg::InvalidArgumentError("--format exr needs --envmap");
  }
  MG_ASSIGN_OR_RETURN(mg::Lighting lighting, ChooseLighting(o));
  const auto dtype = o.dtype == "float32" ? torch::kFloat32 : torch::kFloat64;
  maps = maps.to(dtype);
  const int64_t res = maps.size(-1);
  torch::NoGradGuard no_grad;
  // One view at a time keeps memory at a few maps' worth at 2048^2.
  std::vector<torch::Tensor> renders;
  for (int64_t v = 0; v < lighting.num_views(); ++v) {
    const mg::FlashRenderer renderer(lighting.Select({v}), res, dtype);
    renders.push_back(renderer.Render(maps)[0][0]);  // [3,H,W]
  }
  MG_RETURN_IF_ERROR(
      mg::WriteRenders(torch::stack(renders), o.out, o.format == "png16"));
  std::printf("rendered %lld views at %lld^2 into %s\n",
              static_cast<long long>(renders.size()),
              static_cast<long long>(res), o.out.c_str());
  return mg::OkStatus();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Render SVBRDF maps under flash lights (public renderer)."};
  Options o;
  app.add_option("--maps", o.maps,
                 "folder with dif.png, nom.png, rgh.png, spe.png (or a "
                 "maps.f32 file)")
      ->required();
  app.add_option("--capture", o.capture,
                 "capture folder (calibration txt files are enough)");
  app.add_option("--out", o.out,
                 "output folder for NN.png and all.png (or the relit "
                 "outputs of --envmap)")
      ->required();
  app.add_option("--format", o.format,
                 "png8 or png16; with --envmap also exr (linear radiance)")
      ->check(CLI::IsMember({"png8", "png16", "exr"}));
  app.add_option("--preset", o.preset, mg::PresetHelp())
      ->check(CLI::IsMember(mg::PresetNames()));
  app.add_option("--im-size", o.im_size_cm,
                 "preset: side of the material square, cm; --envmap: side of "
                 "one copy of the maps (default 10.88)");
  app.add_option("--height", o.height_cm, "preset: flash height, cm");
  app.add_option("--light-power", o.light_power,
                 "preset or --point-light: light power (default 1500)");
  app.add_option("--envmap", o.relight.envmap,
                 "relight under an equirectangular .hdr/.exr environment, or "
                 "'default' for the built-in studio");
  app.add_option("--turntable", o.relight.turntable,
                 "--envmap: frames of one turn about the normal (0: a still)")
      ->check(CLI::Range(0, 3600));
  app.add_option("--tilt", o.relight.ibl.tilt_deg,
                 "--envmap: camera angle off the normal, degrees (default 30)")
      ->check(CLI::Range(0.0, 80.0));
  app.add_option("--rotation", o.relight.rotation_deg,
                 "--envmap still: turn of the square, degrees");
  app.add_option("--tiles", o.relight.ibl.tiles,
                 "--envmap: the square holds TILES x TILES copies of the maps")
      ->check(CLI::Range(1, 64));
  app.add_option("--resolution", o.relight.ibl.resolution,
                 "--envmap: frame size, pixels (default 512)")
      ->check(CLI::Range(16, 4096));
  app.add_option("--samples", o.relight.ibl.samples,
                 "--envmap: specular samples per pixel (default 64)")
      ->check(CLI::Range(1, 4096));
  app.add_option("--exposure", o.relight.exposure_stops,
                 "--envmap: exposure in stops (default 0)");
  app.add_option("--point-light", o.point_light,
                 "--envmap: add a point light at X Y Z (cm, material frame)")
      ->expected(3);
  app.add_option("--device", o.relight.device, "--envmap: cpu, cuda or cuda:N");
  app.add_option("--dtype", o.dtype, "render precision")
      ->check(CLI::IsMember({"float32", "float64"}));
  app.add_option("--threads", o.threads,
                 "LibTorch threads (default: all cores)");
  app.set_version_flag("--version", std::string("mgrender ") + mg::kVersion);
  CLI11_PARSE(app, argc, argv);
  // Refused at start-up, before any file is read.
  if (auto device = mg::ParseDevice(o.relight.device); !device.ok()) {
    std::fprintf(stderr, "mgrender: %s\n", device.status().ToString().c_str());
    return 1;
  }
  mg::SetEngineThreads(o.threads);
  mg::Status status;
  try {
    status = Run(o);
  } catch (const c10::Error& e) {
    status = mg::InternalError(e.what_without_backtrace());
  }
  if (!status.ok()) {
    std::fprintf(stderr, "mgrender: %s\n", status.ToString().c_str());
    return 1;
  }
  return 0;
}
