#include "bench/mgbench/device_jobs.h"

#include <torch/torch.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "bench/mgbench/bench_model.h"
#include "bench/mgbench/configs.h"
#include "bench/mgbench/curve.h"
#include "bench/mgbench/scenes.h"
#include "core/engine/device_memory.h"
#include "core/engine/environment_map.h"
#include "core/engine/flash_renderer.h"
#include "core/engine/ibl_renderer.h"
#include "core/engine/json_writer.h"
#include "core/engine/optim/reconstruct.h"
#include "core/engine/studio_environment.h"
#include "core/engine/threads.h"

namespace mg::bench {

namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// An in-manifold scene with its maps upsampled to the photos' full size and
// rendered there, so the default job refines as it does on real photos.
Scene FullSizeScene(const Model& model, const DeviceJobSettings& s) {
  Scene scene = InManifoldScene(model, 1, s.views);
  namespace F = torch::nn::functional;
  torch::NoGradGuard no_grad;
  const int64_t r = s.photo_resolution;
  scene.truth =
      F::interpolate(scene.truth, F::InterpolateFuncOptions()
                                      .size(std::vector<int64_t>{r, r})
                                      .mode(torch::kBicubic)
                                      .align_corners(false))
          .clamp(-1, 1);
  scene.capture = RenderScene(scene.truth, scene.capture.lighting);
  scene.name = "manifold-1-" + std::to_string(r);
  return scene;
}

// The server's preview: the studio environment on the device.
StatusOr<double> PreviewSeconds(const torch::Tensor& maps,
                                const DeviceJobSettings& s) {
  const auto t0 = Clock::now();
  const auto opts =
      torch::TensorOptions().dtype(torch::kFloat32).device(s.device);
  MG_ASSIGN_OR_RETURN(EnvironmentMap env,
                      EnvironmentMap::FromRadiance(StudioEnvironment(), opts));
  IblOptions ibl;
  ibl.resolution = s.preview_resolution;
  const IblRenderer renderer(&env, ibl, opts);
  torch::NoGradGuard no_grad;
  GammaEncode(renderer.RenderLinear(maps.to(opts), 0)).cpu();
  return Since(t0);
}

std::string MemoryJson(torch::Device device) {
  const DeviceMemory m = DeviceMemoryOf(device);
  JsonObject j;
  j.Add("peak_bytes", m.peak_bytes)
      .Add("reserved_bytes", m.reserved_bytes)
      .Add("total_bytes", m.total_bytes);
  return j.str();
}

// The whole default job as a user gets it from an in-memory capture: its
// curve run (Reconstruct, less the error evaluations) and the preview of the
// maps it returned.
StatusOr<std::string> DefaultJobJson(const RunRecord& run,
                                     const DeviceJobSettings& s) {
  MG_ASSIGN_OR_RETURN(const double preview_s, PreviewSeconds(run.maps, s));
  JsonObject j;
  j.Add("config", run.config)
      .Add("reconstruct_seconds", run.seconds)
      .Add("preview_seconds", preview_s)
      .Add("job_seconds", run.seconds + preview_s)
      .Add("iterations", run.iterations)
      .Add("trial_iterations", run.trial_iterations)
      .Add("heldout_rmse", run.final_errors.heldout_rmse);
  std::printf("default job: %.2f s (reconstruct %.2f s + preview %.2f s)\n",
              run.seconds + preview_s, run.seconds, preview_s);
  return j.str();
}

StatusOr<Scene> SceneFor(const Model& model, const DeviceJobSettings& s) {
  if (s.scene == "manifold-1") return FullSizeScene(model, s);
  if (s.scene == "cards-blue") {
#ifdef MG_BENCH_IO
    return CaptureScene(s.cards_dir, 0);
#else
    return FailedPreconditionError(
        "cards-blue needs image I/O: this mgbench was built with "
        "MG_ENGINE_ONLY");
#endif
  }
  return InvalidArgumentError(
      "--device-jobs runs scene manifold-1 or "
      "cards-blue, not '" +
      s.scene + "'");
}

// Seconds at which `run` first has held-out error <= `target`; -1: never.
double SecondsToReach(const RunRecord& run, double target) {
  for (const CurvePoint& p : run.points)
    if (p.errors.heldout_rmse <= target) return p.seconds;
  return -1;
}

// device_jobs.json with the runs so far (the first is the default job).
Status WriteDeviceJobs(const DeviceJobSettings& s, const Scene& scene,
                       const std::string& note, const std::string& default_job,
                       const std::vector<RunRecord>& runs,
                       const std::vector<std::string>& memory,
                       const std::string& out_dir) {
  double public_final = -1;
  for (const RunRecord& r : runs)
    if (r.config == "public") public_final = r.final_errors.heldout_rmse;
  std::string items;
  for (size_t i = 0; i < runs.size(); ++i) {
    const RunRecord& r = runs[i];
    JsonObject j;
    j.Add("config", r.config)
        .Add("status", r.status)
        .Add("steps", r.steps)
        .Add("seconds", r.seconds)
        .Add("step_ms", r.steps > 0 ? 1e3 * r.seconds / r.steps : 0.0)
        .Add("heldout_rmse", r.final_errors.heldout_rmse)
        .Add("seconds_to_public_final",
             public_final >= 0 ? SecondsToReach(r, public_final) : -1.0)
        .Raw("memory", memory[i]);
    items += (i ? "," : "") + j.str();
  }
  JsonObject out;
  out.Add("model", note)
      .Add("device", s.device.str())
      .Add("scene", scene.name)
      .Add("photo_resolution", scene.capture.resolution())
      .Add("views", scene.capture.num_views())
      .Add("public_final_heldout_rmse", public_final)
      .Raw("default_job", default_job)
      .Raw("configs", "[" + items + "]")
      .Raw("curves", RunsToJson(runs));
  return WriteFile(out_dir + "/device_jobs.json", out.str());
}

}  // namespace

RandomModelSpec FullSizeGenerator() {
  RandomModelSpec spec = PublicSizeSpec();
  spec.vgg = true;
  return spec;
}

Status RunDeviceJobs(const DeviceJobSettings& s, const std::string& out_dir) {
  SetEngineThreads(s.threads);
  std::filesystem::create_directories(out_dir);
  std::string note;
  MG_ASSIGN_OR_RETURN(const Model host_model,
                      LoadOrRandomModel(s.model_dir, s.generator, &note));
  MG_ASSIGN_OR_RETURN(const Scene scene, SceneFor(host_model, s));
  // Moved once, as the server does at start-up.
  const Model model = host_model.On(s.device);
  MG_ASSIGN_OR_RETURN(std::vector<BenchConfig> configs,
                      SelectConfigs(s.configs));
  const std::string cache = out_dir + "/cache";
  for (auto& c : configs) {
    c.options.device = s.device;
    c.options.cache_dir = cache;
    ScaleIterations(c.options, s.scale);
  }

  std::vector<RunRecord> runs;
  std::vector<std::string> memory;
  std::string default_job = "null";
  for (const BenchConfig& c : configs) {
    ResetDevicePeak(s.device);
    // The partial run is written as it goes.
    const PointSink partial =
        PeriodicWriter(runs, [&](const std::vector<RunRecord>& so_far) {
          std::vector<std::string> mem = memory;
          mem.push_back(MemoryJson(s.device));
          return WriteDeviceJobs(s, scene, note, default_job, so_far, mem,
                                 out_dir);
        });
    runs.push_back(
        RunCurve(scene, c, &model, s.snapshot_every, s.threads, partial));
    memory.push_back(MemoryJson(s.device));
    const RunRecord& r = runs.back();
    std::printf("%-10s %6d steps %8.2f s %7.1f ms/step heldout %.4f %s\n",
                r.config.c_str(), r.steps, r.seconds,
                r.steps > 0 ? 1e3 * r.seconds / r.steps : 0.0,
                r.final_errors.heldout_rmse, r.status.c_str());
    std::fflush(stdout);
    if (runs.size() == 1 && r.status == "ok") {
      MG_ASSIGN_OR_RETURN(default_job, DefaultJobJson(r, s));
    }
    MG_RETURN_IF_ERROR(
        WriteDeviceJobs(s, scene, note, default_job, runs, memory, out_dir));
  }
  return OkStatus();
}

}  // namespace mg::bench
