#include "bench/mgbench/matrix.h"

#include <torch/torch.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "bench/mgbench/configs.h"
#include "bench/mgbench/curve.h"
#include "bench/mgbench/scenes.h"
#include "core/engine/json_writer.h"
#include "core/engine/optim/starts.h"
#include "core/engine/threads.h"
#ifdef MG_BENCH_IO
#include "bench/mgbench/plot.h"
#endif

namespace mg::bench {

namespace {

std::vector<std::string> Split(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

StatusOr<Scene> MakeScene(const std::string& name, const MatrixSettings& s,
                          const Model& model) {
  if (name.rfind("manifold-", 0) == 0) {
    const std::string digits = name.substr(9);
    if (digits.empty() ||
        digits.find_first_not_of("0123456789") != std::string::npos)
      return InvalidArgumentError("scene '" + name +
                                  "': expected manifold-<seed>");
    return InManifoldScene(model, std::stoull(digits), s.views);
  }
  if (name == "cards-blue") {
#ifdef MG_BENCH_IO
    if (s.cards_dir.empty())
      return NotFoundError("cards-blue: no capture folder (--cards DIR)");
    return CaptureScene(s.cards_dir, s.scene_resolution);
#else
    return UnimplementedError(
        "cards-blue needs image I/O: this mgbench was built with "
        "MG_ENGINE_ONLY");
#endif
  }
  return ProceduralScene(name, s.scene_resolution, s.views, 7);
}

}  // namespace

MatrixSettings QuickMatrix() {
  MatrixSettings s;
  s.scale = 0.1;
  s.scene_resolution = 64;
  s.generator.resolution = 64;
  s.generator.max_channels = 32;
  s.generator.mapping_layers = 2;
  s.generator.vgg = true;
  s.scenes = "manifold-1,glossy,cards-blue";
  s.snapshot_every = 5;
  return s;
}

MatrixSettings FullMatrix() {
  MatrixSettings s;
  s.scale = 1;
  s.scene_resolution = 256;
  s.generator = PublicSizeSpec();
  s.generator.vgg = true;
  s.scenes =
      "manifold-1,manifold-2,diffuse,glossy,metallic,normals,stochastic,"
      "cards-blue";
  s.snapshot_every = 25;
  return s;
}

Status RunMatrix(const MatrixSettings& s, const std::string& out_dir) {
  // Threads and the host allocator first: the specular start derived
  // below runs with them, as every timed run does.
  SetEngineThreads(s.threads);
  std::filesystem::create_directories(out_dir);
  std::string model_note;
  MG_ASSIGN_OR_RETURN(Model model,
                      LoadOrRandomModel(s.model_dir, s.generator, &model_note));
  MG_ASSIGN_OR_RETURN(auto configs, SelectConfigs(s.configs));
  // The derived specular start is cached once per model, as in a
  // deployment's data directory; derive it before any run is timed.
  const std::string cache = out_dir + "/cache";
  MG_RETURN_IF_ERROR(SpecularStart(model, cache).status());
  for (auto& c : configs) {
    c.options.cache_dir = cache;
    c.options.device = s.device;
  }
  std::vector<Scene> scenes;
  for (const auto& name : Split(s.scenes)) {
    auto scene = MakeScene(name, s, model);
    if (!scene.ok()) {
      std::fprintf(stderr, "mgbench: skipping scene %s: %s\n", name.c_str(),
                   scene.status().ToString().c_str());
      continue;
    }
    scenes.push_back(std::move(*scene));
  }
  if (scenes.empty()) return InvalidArgumentError("no usable scene");

  std::printf("%-18s %-12s %8s %6s %9s %9s %9s %s\n", "config", "scene",
              "seconds", "steps", "input", "heldout", "ssim", "start");
  std::vector<RunRecord> runs;
  for (const auto& scene : scenes) {
    for (auto config : configs) {
      ScaleIterations(config.options, s.scale);
      RunRecord r = RunCurve(
          scene, config, &model, s.snapshot_every, s.threads,
          PeriodicWriter(runs, [&](const std::vector<RunRecord>& so_far) {
            return WriteFile(out_dir + "/bench.json", RunsToJson(so_far));
          }));
      std::printf("%-18s %-12s %8.2f %6d %9.4f %9.4f %9.4f %s%s\n",
                  r.config.c_str(), r.scene.c_str(), r.seconds, r.steps,
                  r.final_errors.input_rmse, r.final_errors.heldout_rmse,
                  r.final_errors.heldout_ssim, r.start.c_str(),
                  r.status == "ok" ? "" : ("  ERROR " + r.status).c_str());
      std::fflush(stdout);
      runs.push_back(std::move(r));
      // Rewritten after every run so an interrupted benchmark keeps data.
      MG_RETURN_IF_ERROR(WriteFile(out_dir + "/bench.json", RunsToJson(runs)));
    }
  }
  JsonObject meta;
  meta.Add("model", model_note)
      .Add("scale", s.scale)
      .Add("scene_resolution", s.scene_resolution)
      .Add("working_resolution", model.generator->architecture().resolution)
      .Add("views", s.views)
      .Add("snapshot_every", s.snapshot_every)
      .Add("threads", static_cast<int>(torch::get_num_threads()))
      .Add("note",
           "seconds exclude the benchmark's own evaluation of the snapshots; "
           "RMSEs are over gamma-encoded values in [0,1]");
  MG_RETURN_IF_ERROR(WriteFile(out_dir + "/bench_meta.json", meta.str()));
#ifdef MG_BENCH_IO
  MG_RETURN_IF_ERROR(WriteErrorPlots(runs, out_dir));
#endif
  return OkStatus();
}

}  // namespace mg::bench
