// mgsample: reduces a registered capture folder (e.g. the 1024^2 cards-blue
// photos) to a smaller working resolution, keeping its calibration files.
#include <torch/torch.h>

#include <CLI/CLI.hpp>
#include <cstdio>

#include "core/engine/capture.h"
#include "core/engine/threads.h"
#include "core/io/capture_io.h"
#include "generated/version.h"

int main(int argc, char** argv) {
  CLI::App app{"Resample a capture folder's photos (calibration kept)."};
  std::string in, out;
  int64_t resolution = 512;
  int threads = 0;
  app.add_option("--in", in, "registered capture folder")->required();
  app.add_option("--out", out, "output capture folder")->required();
  app.add_option("--resolution", resolution, "side of the output photos, px")
      ->check(CLI::Range(8, 8192));
  app.add_option("--threads", threads, "LibTorch threads (default: all cores)");
  app.set_version_flag("--version", std::string("mgsample ") + mg::kVersion);
  CLI11_PARSE(app, argc, argv);
  mg::SetEngineThreads(threads);

  auto capture = mg::LoadCapture(in);
  if (!capture.ok()) {
    std::fprintf(stderr, "mgsample: %s\n", capture.status().ToString().c_str());
    return 1;
  }
  // [N,3,R,R] box-filtered; +0.5 level turns the writer's floor() into
  // rounding, so the 8-bit photos carry no half-level darkening.
  capture->images =
      (mg::ResampleImages(capture->images, resolution) + 0.5 / 255).clamp(0, 1);
  const mg::Status status = mg::WriteCapture(*capture, out);
  if (!status.ok()) {
    std::fprintf(stderr, "mgsample: %s\n", status.ToString().c_str());
    return 1;
  }
  std::printf("wrote %lld photos at %lld^2 to %s\n",
              static_cast<long long>(capture->num_views()),
              static_cast<long long>(resolution), out.c_str());
  return 0;
}
