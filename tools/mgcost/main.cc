// mgcost: a reconstruction's estimated peak memory (core/engine/cost_model.h)
// next to the peak it really reaches. Run one configuration per process:
// the resident peak only ever rises within a process.
#include <torch/torch.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/engine/cost_model.h"
#include "core/engine/threads.h"
#include "core/io/capture_io.h"
#include "core/io/result_writer.h"
#include "generated/version.h"

namespace {

namespace fs = std::filesystem;

// A field of /proc/self/status in bytes ("VmRSS", "VmHWM"); -1 if absent.
int64_t ProcStatusBytes(const std::string& field) {
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key) {
    if (key == field + ":") {
      int64_t kb = 0;
      in >> kb;
      return kb * 1024;
    }
    in.ignore(1 << 20, '\n');
  }
  return -1;
}

// Restarts VmHWM at the current resident size (Linux >= 4.0).
bool ResetResidentPeak() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
  return static_cast<bool>(out.flush());
}

// `views` smooth random photos of side `size` under seven ring flashes
// ~17 cm above a 6.8 cm square (the layout of a phone capture).
mg::Capture SyntheticCapture(int views, int size) {
  mg::Capture c;
  auto pos = torch::zeros({views, 3}, torch::kFloat64);
  for (int i = 0; i < views; ++i) {
    const double a = 2 * M_PI * i / views, r = i == 0 ? 0.0 : 2.5;
    pos[i][0] = r * std::cos(a);
    pos[i][1] = r * std::sin(a);
    pos[i][2] = 17.0;
    c.names.push_back(std::to_string(i));
  }
  c.lighting.camera_pos = pos;
  c.lighting.light_pos = pos.clone();
  c.lighting.light_power = torch::full({3}, 1500.0, torch::kFloat64);
  c.lighting.im_size_cm = 6.848;
  torch::manual_seed(1);
  auto low = torch::rand({views, 3, 8, 8});
  c.images = torch::nn::functional::interpolate(
                 low, torch::nn::functional::InterpolateFuncOptions()
                          .size(std::vector<int64_t>{size, size})
                          .mode(torch::kBilinear)
                          .align_corners(false))
                 .clamp(0, 1)
                 .contiguous();
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Estimated vs. measured peak memory of one reconstruction (one "
      "configuration per process)"};
  int views = 7, photo = 256, threads = 1;
  std::string method = "perpixel", init = "adaptive", model_path, work_dir;
  bool estimate_only = false;
  mg::ReconstructOptions o;
  o.iterations = 10;
  app.add_option("--views", views, "photos in the capture")
      ->check(CLI::Range(1, 64));
  app.add_option("--photo", photo, "photo side in pixels")
      ->check(CLI::Range(8, 8192));
  app.add_option("--method", method, "perpixel|materialgan")
      ->check(CLI::IsMember({"perpixel", "materialgan"}));
  app.add_option("--init", init, "materialgan start selection");
  app.add_option("--model", model_path, "model directory (materialgan)");
  app.add_option("--working-resolution", o.working_resolution, "per-pixel");
  app.add_option("--refine", o.refine_resolutions, "refinement resolutions");
  app.add_option("--iterations", o.iterations, "main-fit steps per start");
  app.add_option("--refine-iterations", o.refine_iterations, "per stage");
  app.add_option("--trial-iterations", o.trial_iterations, "start trials");
  app.add_option("--holdout", o.holdout, "views left out");
  app.add_option("--threads", threads, "LibTorch threads");
  app.add_option("--work-dir", work_dir,
                 "scratch folder for the capture and results (default: a "
                 "temporary one)");
  app.add_flag("--estimate-only", estimate_only, "print the estimate only");
  app.set_version_flag("--version", std::string("mgcost ") + mg::kVersion);
  CLI11_PARSE(app, argc, argv);

  mg::SetEngineThreads(threads);
  o.method =
      method == "perpixel" ? mg::Method::kPerPixel : mg::Method::kMaterialGan;
  if (auto mode = mg::ParseInitMode(init)) o.init = *mode;
  std::unique_ptr<mg::Model> model;
  if (!model_path.empty()) {
    auto loaded = mg::LoadModel(model_path);
    if (!loaded.ok()) {
      std::fprintf(stderr, "%s\n", loaded.status().ToString().c_str());
      return 1;
    }
    model = std::make_unique<mg::Model>(std::move(loaded).value());
  }
  mg::CostInput in;
  in.views = views;
  in.fit_views = views - o.holdout;
  in.photo_side = photo;
  in.stages = mg::StagesFor(o, model.get(), in.fit_views, photo);
  if (model) in.generator = &model->generator->architecture();
  const mg::CostEstimate estimate = mg::EstimateCost(in);
  if (estimate_only) {
    std::printf("{\"estimated_peak_bytes\": %lld, \"peak_stage\": \"%s\"}\n",
                static_cast<long long>(estimate.peak_bytes),
                estimate.peak_stage.c_str());
    return 0;
  }

  const bool temporary = work_dir.empty();
  if (temporary) {
    work_dir =
        (fs::temp_directory_path() / ("mgcost-" + std::to_string(::getpid())))
            .string();
  }
  fs::create_directories(work_dir);
  {
    mg::Capture synthetic = SyntheticCapture(views, photo);
    if (auto s = mg::WriteCapture(synthetic, work_dir + "/capture"); !s.ok()) {
      std::fprintf(stderr, "%s\n", s.ToString().c_str());
      return 1;
    }
  }
  // What a server worker does, from the upload on disk to written results.
  ResetResidentPeak();
  const int64_t baseline = ProcStatusBytes("VmRSS");
  auto capture = mg::LoadCapture(work_dir + "/capture");
  if (!capture.ok()) {
    std::fprintf(stderr, "%s\n", capture.status().ToString().c_str());
    return 1;
  }
  auto result = mg::Reconstruct(*capture, model.get(), o, nullptr, nullptr);
  if (!result.ok()) {
    std::fprintf(stderr, "%s\n", result.status().ToString().c_str());
    return 1;
  }
  if (auto s = mg::WriteReconstruction(*result, work_dir + "/out"); !s.ok()) {
    std::fprintf(stderr, "%s\n", s.ToString().c_str());
    return 1;
  }
  const int64_t peak = ProcStatusBytes("VmHWM") - baseline;
  if (temporary) fs::remove_all(work_dir);
  std::printf(
      "{\"views\": %d, \"photo\": %d, \"method\": \"%s\", "
      "\"working_resolution\": %d, \"refine_max\": %d, "
      "\"estimated_peak_bytes\": %lld, \"measured_peak_bytes\": %lld, "
      "\"peak_stage\": \"%s\"}\n",
      views, photo, method.c_str(), o.working_resolution,
      o.refine_resolutions.empty() ? 0 : o.refine_resolutions.back(),
      static_cast<long long>(estimate.peak_bytes), static_cast<long long>(peak),
      estimate.peak_stage.c_str());
  return 0;
}
