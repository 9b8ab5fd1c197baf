#include "bench/mgbench/stability.h"

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "bench/mgbench/metrics.h"
#include "bench/mgbench/scenes.h"
#include "core/engine/flash_renderer.h"
#include "core/engine/json_writer.h"
#include "core/engine/optim/fit_loop.h"
#include "core/engine/optim/image_loss.h"
#include "core/engine/optim/pixel_maps.h"
#include "core/engine/optim/reconstruct.h"
#include "core/engine/svbrdf_maps.h"
#include "core/engine/threads.h"

namespace mg::bench {

namespace {

struct Case {
  std::string group, name;
  torch::Tensor maps;  // ground truth [1,9,R,R]
  Lighting lighting;
};

// A map set with every channel constant: diffuse, normal xy, roughness and
// specular in the encoded space.
torch::Tensor Constant(int64_t res, double dif, double nx, double ny,
                       double rgh, double spe) {
  auto m = torch::zeros({1, 9, res, res});
  m.narrow(1, channels::kDiffuse, 3).fill_(dif);
  m.narrow(1, channels::kNormal, 1).fill_(nx);
  m.narrow(1, channels::kNormal + 1, 1).fill_(ny);
  m.narrow(1, channels::kRoughness, 1).fill_(rgh);
  m.narrow(1, channels::kSpecular, 3).fill_(spe);
  return m;
}

Lighting Shifted(double z, double x, double power) {
  Lighting l = SpiralLights(7, power);
  l.camera_pos.select(1, 2).fill_(z);
  l.camera_pos.select(1, 0).add_(x);
  l.light_pos = l.camera_pos.clone();
  return l;
}

std::vector<Case> Cases(int64_t res) {
  std::vector<Case> c;
  const Lighting base = SpiralLights(7);
  auto glossy = ProceduralMaps("glossy", res, 1).value();
  c.push_back({"maps", "black", Constant(res, -1, 0, 0, 0, -1), base});
  c.push_back({"maps", "white", Constant(res, 1, 0, 0, 0, 1), base});
  c.push_back({"maps", "mirror", Constant(res, -1, 0, 0, -1, 1), base});
  c.push_back({"maps", "roughest", Constant(res, 0, 0, 0, 1, 0), base});
  c.push_back(
      {"maps", "grazing-normals", Constant(res, 0, 0.99, 0.1, 0, 0), base});
  c.push_back({"lights", "touching-z0.5", glossy, Shifted(0.5, 0, 1500)});
  c.push_back({"lights", "grazing-x40-z2", glossy, Shifted(2, 40, 1500)});
  c.push_back({"lights", "far-z500", glossy, Shifted(500, 0, 1500)});
  c.push_back({"lights", "power-1e-3", glossy, SpiralLights(7, 1e-3)});
  c.push_back({"lights", "power-1e7", glossy, SpiralLights(7, 1e7)});
  return c;
}

struct Tally {
  int runs = 0, with_events = 0, events = 0, recovered = 0, failed = 0,
      nonfinite_maps = 0;
};

std::string RunJson(const std::string& group, const std::string& name,
                    const std::string& method, const std::string& extra,
                    const StatusOr<ReconstructResult>& r, Tally& t,
                    double seconds) {
  ++t.runs;
  JsonObject j;
  j.Add("group", group)
      .Add("case", name)
      .Add("method", method)
      .Add("variant", extra)
      .Add("seconds", seconds);
  if (!r.ok()) {
    ++t.failed;
    j.Add("status", r.status().ToString());
    return j.str();
  }
  const bool finite = AllFinite(r->maps);
  if (!finite) ++t.nonfinite_maps;
  t.events += r->nonfinite_events;
  if (r->nonfinite_events > 0) {
    ++t.with_events;
    ++t.recovered;
  }
  j.Add("status", "ok")
      .Add("nonfinite_events", r->nonfinite_events)
      .Add("maps_finite", finite)
      .Add("final_mse", r->final_mse)
      .Add("heldout_rmse", r->heldout_rmse);
  return j.str();
}

// Per-pixel fit of the same scene in float32 and float64 through the
// engine's loop: the difference in final loss and maps.
std::string PrecisionJson(int64_t res, int iterations) {
  auto truth = ProceduralMaps("normals", res, 2).value();
  const Lighting lights = SpiralLights(7);
  std::vector<double> losses;
  std::vector<torch::Tensor> maps;
  std::vector<int> events;
  for (auto dtype : {torch::kFloat32, torch::kFloat64}) {
    auto opts = torch::TensorOptions().dtype(dtype);
    FlashRenderer renderer(lights, res, opts);
    torch::Tensor targets;
    {
      torch::NoGradGuard ng;
      targets = renderer.Render(truth.to(opts))[0];
    }
    ImageLoss loss(targets, nullptr, ImageLossOptions());
    PixelMaps pixels(PixelMaps::ConstInit(res, opts), PixelParam::kBounded);
    FitProblem problem;
    problem.groups.push_back({"pixels", {pixels.variable()}, {Phase::kPixels}});
    problem.single_phase = Phase::kPixels;
    problem.evaluate = [&](Phase phase) {
      return loss(renderer.RenderLinear(pixels.Encoded()), phase);
    };
    FitSettings fs;
    fs.stage = "precision";
    fs.start = "const";
    fs.iterations = iterations;
    fs.lr = 0.01;
    FitContext ctx;
    ctx.job_start = std::chrono::steady_clock::now();
    auto out = RunFit(problem, fs, ctx);
    losses.push_back(out.ok() ? out->total[0] : NAN);
    events.push_back(ctx.nonfinite_events);
    torch::NoGradGuard ng;
    maps.push_back(pixels.Encoded().to(torch::kFloat64));
  }
  JsonObject j;
  j.Add("scene", "normals")
      .Add("iterations", iterations)
      .Add("loss_float32", losses[0])
      .Add("loss_float64", losses[1])
      .Add("relative_loss_difference",
           std::abs(losses[0] - losses[1]) / std::max(1e-30, losses[1]))
      .Add("map_rmse_float32_vs_float64", Rmse(maps[0], maps[1]))
      .Add("nonfinite_events_float32", events[0])
      .Add("nonfinite_events_float64", events[1]);
  std::printf("float32 vs float64: loss %.6g vs %.6g, map RMSE %.3g\n",
              losses[0], losses[1], Rmse(maps[0], maps[1]));
  return j.str();
}

}  // namespace

Status RunStability(const StabilitySettings& s, const std::string& out_dir) {
  std::filesystem::create_directories(out_dir);
  SetEngineThreads(s.threads);
  RandomModelSpec spec = s.generator;
  spec.resolution = s.resolution;
  MG_ASSIGN_OR_RETURN(Model model, RandomModel(spec));
  Tally tally;
  std::vector<std::string> runs;
  auto run = [&](const std::string& group, const std::string& name,
                 const Capture& capture, ReconstructOptions o,
                 const std::string& variant) {
    o.iterations = s.iterations;
    o.trial_iterations = std::max(1, s.iterations / 10);
    o.holdout = 2;
    o.working_resolution = s.resolution;  // per-pixel: the scene's size
    o.cache_dir = out_dir + "/cache";
    const auto t0 = std::chrono::steady_clock::now();
    auto r = Reconstruct(capture, &model, o, nullptr, nullptr);
    const double sec =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
            .count();
    const std::string method =
        o.method == Method::kPerPixel ? "perpixel" : "materialgan";
    runs.push_back(RunJson(group, name, method, variant, r, tally, sec));
    std::printf(
        "  %-7s %-16s %-11s %-22s %s events=%d\n", group.c_str(), name.c_str(),
        method.c_str(), variant.c_str(),
        r.ok() ? (AllFinite(r->maps) ? "ok" : "NONFINITE-MAPS") : "FAILED",
        r.ok() ? r->nonfinite_events : -1);
    std::fflush(stdout);
  };
  ReconstructOptions latent, pixel;
  latent.init = InitMode::kMean;
  pixel.method = Method::kPerPixel;
  ReconstructOptions pixel_public = pixel;
  pixel_public.public_mode = true;
  for (const auto& c : Cases(s.resolution)) {
    const Capture capture = RenderScene(c.maps, c.lighting);
    run(c.group, c.name, capture, latent, "mean start");
    run(c.group, c.name, capture, pixel, "bounded");
    run(c.group, c.name, capture, pixel_public, "public direct");
  }
  const Capture glossy = RenderScene(
      ProceduralMaps("glossy", s.resolution, 1).value(), SpiralLights(7));
  for (double lr : {1e-3, 0.02, 0.2, 1.0, 5.0}) {
    for (auto mode : {OptimizerMode::kAdam, OptimizerMode::kPublicFreshAdam}) {
      const std::string opt =
          mode == OptimizerMode::kAdam ? "persistent" : "fresh";
      char name[32];
      std::snprintf(name, sizeof(name), "lr-%g", lr);
      ReconstructOptions o = latent;
      o.lr = lr;
      o.optimizer = mode;
      run("lr", name, glossy, o, opt + " adam");
      ReconstructOptions p = pixel;
      p.lr = lr;
      p.optimizer = mode;
      run("lr", name, glossy, p, opt + " adam");
    }
  }
  JsonObject summary;
  summary.Add("runs", tally.runs)
      .Add("runs_with_nonfinite_events", tally.with_events)
      .Add("nonfinite_events", tally.events)
      .Add("recovered_runs", tally.recovered)
      .Add("failed_runs", tally.failed)
      .Add("runs_ending_with_nonfinite_maps", tally.nonfinite_maps);
  std::string list = "[";
  for (size_t i = 0; i < runs.size(); ++i) list += (i ? "," : "") + runs[i];
  JsonObject out;
  out.Add("resolution", s.resolution)
      .Add("iterations", s.iterations)
      .Raw("summary", summary.str())
      .Raw("precision", PrecisionJson(s.resolution, s.iterations))
      .Raw("runs", list + "]");
  std::ofstream f(out_dir + "/stability.json");
  f << out.str() << "\n";
  std::printf(
      "stability: %d runs, %d with non-finite events (%d events), "
      "%d recovered, %d failed, %d ended non-finite\n",
      tally.runs, tally.with_events, tally.events, tally.recovered,
      tally.failed, tally.nonfinite_maps);
  if (tally.nonfinite_maps > 0)
    return InternalError(std::to_string(tally.nonfinite_maps) +
                         " runs ended with non-finite maps");
  return OkStatus();
}

}  // namespace mg::bench
