#include "bench/mgbench/throughput.h"

#include <torch/cuda.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>

#include "bench/mgbench/scenes.h"
#include "core/engine/flash_renderer.h"
#include "core/engine/json_writer.h"
#include "core/engine/optim/adam.h"
#include "core/engine/optim/fit_loop.h"
#include "core/engine/optim/image_loss.h"
#include "core/engine/optim/latent_problem.h"
#include "core/engine/optim/pixel_maps.h"
#include "core/engine/optim/starts.h"
#include "core/engine/threads.h"

namespace mg::bench {

namespace {

using Clock = std::chrono::steady_clock;

// Renderer arithmetic per pixel and view, counted from RenderLinear and the
// gamma encoding (dot products, GGX, Fresnel, Smith, sums): an estimate.
constexpr double kRenderFlopPerPixelView = 80;
// Backward passes with frozen weights need only input gradients (~1x the
// forward); the renderer's elementwise backward ~2x.
constexpr double kConvFwdBwdFactor = 2, kRenderFwdBwdFactor = 3;
// Adam per parameter element: moments, bias correction, sqrt, divide.
constexpr double kAdamFlopPerElement = 12;

struct Device {
  torch::Device device{torch::kCPU};
  void Sync() const {
    if (device.is_cuda()) torch::cuda::synchronize();
  }
  torch::TensorOptions F32() const {
    return torch::TensorOptions().dtype(torch::kFloat32).device(device);
  }
};

// Median seconds of `repeats` calls after one warm-up call.
double TimeIt(const Device& d, int repeats, const std::function<void()>& fn) {
  fn();
  d.Sync();
  std::vector<double> t;
  for (int i = 0; i < std::max(1, repeats); ++i) {
    const auto t0 = Clock::now();
    fn();
    d.Sync();
    t.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

// Forward FLOPs of the synthesis network per sample (convolutions only).
double GeneratorFlops(const stylegan2::Architecture& a) {
  const auto& c = a.block_channels;
  double f = 2.0 * c[0] * c[0] * 9 * 16 + 2.0 * c[0] * a.image_channels * 16;
  for (size_t b = 1; b < c.size(); ++b) {
    const double r = 4 << b;
    f += 2.0 * c[b - 1] * c[b] * 9 * (r / 2) * (r / 2);  // up-conv
    f += 2.0 * c[b] * c[b] * 9 * r * r;                  // conv
    f += 2.0 * c[b] * a.image_channels * r * r;          // ToRGB
  }
  return f;
}

// Forward FLOPs of VGG-19 to conv4_2 per image of side `res`.
double VggFlops(int64_t res) {
  const double px = static_cast<double>(res) * res;
  const double convs[][3] = {{3, 64, 1},     {64, 64, 1},    {64, 128, 4},
                             {128, 128, 4},  {128, 256, 16}, {256, 256, 16},
                             {256, 256, 16}, {256, 256, 16}, {256, 512, 64},
                             {512, 512, 64}};
  double f = 0;
  for (const auto& c : convs) f += 2 * c[0] * c[1] * 9 * px / c[2];
  return f;
}

// One measurement's pieces: renderer and loss over random target photos.
struct Setup {
  const Model* model_ptr = nullptr;
  std::unique_ptr<FlashRenderer> renderer;
  std::unique_ptr<ImageLoss> loss;
  const Model& model() const { return *model_ptr; }
};

Setup MakeSetup(const Model& model, const Device& d, int views, bool vgg,
                int64_t res_override = 0) {
  Setup u;
  u.model_ptr = &model;
  const int64_t res = res_override > 0
                          ? res_override
                          : model.generator->architecture().resolution;
  u.renderer =
      std::make_unique<FlashRenderer>(SpiralLights(views), res, d.F32());
  torch::manual_seed(3);
  auto targets = torch::rand({views, 3, res, res}, d.F32());
  u.loss = std::make_unique<ImageLoss>(targets, vgg ? model.vgg : nullptr,
                                       ImageLossOptions());
  return u;
}

std::vector<LatentStart> Starts(const Model& model, int batch) {
  std::vector<LatentStart> starts;
  for (int b = 0; b < batch; ++b) {
    LatentStart s = MeanStart(model);
    s.name = "s" + std::to_string(b);
    starts.push_back(s);
  }
  return starts;
}

// Seconds per step of the engine's own latent loop (LatentProblem + RunFit).
StatusOr<double> LatentIterationSeconds(const Setup& u, int batch, int steps,
                                        const Device& d) {
  LatentProblem problem(*u.model().generator, *u.renderer, *u.loss,
                        Starts(u.model(), batch), u.renderer->light_power(),
                        false);
  FitSettings fs;
  fs.stage = "throughput";
  fs.start = problem.start_names();
  fs.iterations = 1;
  FitContext ctx;
  ctx.job_start = Clock::now();
  MG_RETURN_IF_ERROR(RunFit(problem.problem(), fs, ctx).status());  // warm-up
  d.Sync();
  // Alternate every step, so an even count averages W+ and noise steps.
  fs.phase_steps = 1;
  fs.iterations = 2 * ((steps + 1) / 2);
  const auto t0 = Clock::now();
  MG_RETURN_IF_ERROR(RunFit(problem.problem(), fs, ctx).status());
  d.Sync();
  return std::chrono::duration<double>(Clock::now() - t0).count() /
         fs.iterations;
}

std::string Stage(const std::string& name, double seconds, double flop) {
  JsonObject j;
  j.Add("stage", name)
      .Add("seconds", seconds)
      .Add("gflop", flop / 1e9)
      .Add("gflops", flop / 1e9 / seconds);
  std::printf("  %-16s %9.4f s  %9.3f GFLOP  %8.2f GFLOP/s\n", name.c_str(),
              seconds, flop / 1e9, flop / 1e9 / seconds);
  return j.str();
}

std::string JoinArray(const std::vector<std::string>& items) {
  std::string s = "[";
  for (size_t i = 0; i < items.size(); ++i) s += (i ? "," : "") + items[i];
  return s + "]";
}

// A latent job assembled from the engine's pieces on the device: trial of
// both starts batched, then the main run (no refinement or preview;
// --device-jobs times the jobs users submit, through Reconstruct).
StatusOr<double> JobSeconds(const Setup& u, int trial_iterations, int batch,
                            int iterations, double lr, OptimizerMode mode,
                            const Device& d) {
  const auto t0 = Clock::now();
  std::vector<LatentStart> starts = {MeanStart(u.model())};
  MG_ASSIGN_OR_RETURN(LatentStart spec, SpecularStart(u.model(), ""));
  starts.push_back(spec);
  FitContext ctx;
  ctx.job_start = t0;
  FitSettings fs;
  fs.lr = lr;
  fs.optimizer = mode;
  if (trial_iterations > 0) {
    LatentProblem trial(*u.model().generator, *u.renderer, *u.loss, starts,
                        u.renderer->light_power(), false);
    fs.stage = "trial";
    fs.start = trial.start_names();
    fs.iterations = trial_iterations;
    MG_RETURN_IF_ERROR(RunFit(trial.problem(), fs, ctx).status());
  }
  starts.resize(batch);
  LatentProblem run(*u.model().generator, *u.renderer, *u.loss, starts,
                    u.renderer->light_power(), false);
  fs.stage = "optimise";
  fs.start = run.start_names();
  fs.iterations = iterations;
  MG_RETURN_IF_ERROR(RunFit(run.problem(), fs, ctx).status());
  d.Sync();
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

ThroughputSettings QuickThroughput() {
  ThroughputSettings s;
  s.generator.resolution = 64;
  s.generator.max_channels = 32;
  s.generator.mapping_layers = 2;
  s.resolutions = {32, 64, 128, 256};
  return s;
}

ThroughputSettings FullSizeThroughput() {
  ThroughputSettings s;
  s.generator = PublicSizeSpec();
  s.vgg_max_views = 25;
  s.resolutions = {64, 128, 256, 512, 1024};
  s.repeats = 5;
  return s;
}

ThroughputSettings IterationThroughput() {
  ThroughputSettings s = FullSizeThroughput();
  s.batch = 1;
  s.photo_counts.clear();
  s.resolutions.clear();
  s.repeats = 3;
  return s;
}

Status RunThroughput(const ThroughputSettings& s, const std::string& out_dir) {
  std::filesystem::create_directories(out_dir);
  SetEngineThreads(s.threads);
  const auto bench_start = Clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(Clock::now() - bench_start).count();
  };
  Device d;
  try {
    d.device = torch::Device(s.device);
  } catch (const c10::Error& e) {
    return InvalidArgumentError("--device " + s.device + ": " +
                                e.what_without_backtrace());
  }
  if (d.device.is_cuda() && !torch::cuda::is_available())
    return FailedPreconditionError("--device " + s.device +
                                   ": this LibTorch sees no CUDA device");
  JsonObject out;
  out.Add("device", s.device)
      .Add("threads", static_cast<int>(torch::get_num_threads()))
      .Add("views", s.views)
      .Add("batch", s.batch);
  try {
    // Convolution throughput: a 3x3, 256 -> 256 conv on 64^2 (forward).
    {
      const int64_t n = d.device.is_cuda() ? 16 : 2;
      auto x = torch::randn({n, 256, 64, 64}, d.F32());
      auto w = torch::randn({256, 256, 3, 3}, d.F32());
      const double sec = TimeIt(d, s.repeats, [&] {
        torch::NoGradGuard ng;
        torch::conv2d(x, w, {}, 1, 1);
      });
      const double flop = 2.0 * n * 256 * 256 * 9 * 64 * 64;
      out.Add("conv_gflops", flop / 1e9 / sec)
          .Add("conv_shape", "[" + std::to_string(n) +
                                 ",256,64,64] * [256,256,3,3], forward");
      std::printf("conv 3x3 256->256 @64^2: %.2f GFLOP/s\n", flop / 1e9 / sec);
    }
    std::string note;
    RandomModelSpec spec = s.generator;
    spec.vgg = true;
    MG_ASSIGN_OR_RETURN(Model model,
                        LoadOrRandomModel(s.model_dir, spec, &note));
    if (!model.vgg) {
      MG_ASSIGN_OR_RETURN(model.vgg, RandomVgg(spec.seed + 1000));
    }
    model.generator->To(d.F32());
    model.vgg->To(d.F32());
    if (model.latent_avg.defined())
      model.latent_avg = model.latent_avg.to(d.F32());
    if (model.latent_const_w.defined())
      model.latent_const_w = model.latent_const_w.to(d.F32());
    for (auto& t : model.latent_const_noise) t = t.to(d.F32());
    out.Add("model", note);
    Setup u = MakeSetup(model, d, s.views, true);
    const auto& arch = u.model().generator->architecture();
    const int64_t res = arch.resolution;
    const int64_t b = s.batch, n = s.views;
    out.Add("resolution", static_cast<int>(res))
        .Add("generator_parameters", arch.parameter_count);
    std::printf("stages at %lld^2, %lld views, batch %lld:\n",
                static_cast<long long>(res), static_cast<long long>(n),
                static_cast<long long>(b));
    std::vector<std::string> stages;
    auto w = u.model().MeanLatent().to(d.F32()).repeat({b, 1, 1});
    w.set_requires_grad(true);
    auto noise = u.model().generator->ZeroNoise(b);
    for (auto& t : noise) t.set_requires_grad(true);
    const double gen_s = TimeIt(d, s.repeats, [&] {
      u.model().generator->Synthesis(w, noise).sum().backward();
    });
    stages.push_back(Stage("generator", gen_s,
                           kConvFwdBwdFactor * b * GeneratorFlops(arch)));
    auto maps = (torch::rand({b, 9, res, res}, d.F32()) * 1.6 - 0.8)
                    .set_requires_grad(true);
    const double ren_s = TimeIt(d, s.repeats, [&] {
      GammaEncode(u.renderer->RenderLinear(maps)).sum().backward();
    });
    stages.push_back(Stage(
        "renderer", ren_s,
        kRenderFwdBwdFactor * kRenderFlopPerPixelView * b * n * res * res));
    auto images =
        torch::rand({b * n, 3, res, res}, d.F32()).set_requires_grad(true);
    const double vgg_s = TimeIt(d, s.repeats, [&] {
      torch::Tensor sum = torch::zeros({}, d.F32());
      for (const auto& f : u.model().vgg->Extract(images)) sum = sum + f.sum();
      sum.backward();
    });
    stages.push_back(
        Stage("vgg", vgg_s, kConvFwdBwdFactor * b * n * VggFlops(res)));
    std::vector<torch::Tensor> params = noise;
    params.push_back(w);
    int64_t elements = 0;
    for (auto& p : params) {
      p.mutable_grad() = torch::randn_like(p);
      elements += p.numel();
    }
    AdamGroup adam(params, 0.02, OptimizerMode::kAdam);
    const double adam_s = TimeIt(d, s.repeats, [&] { adam.Step(); });
    stages.push_back(
        Stage("optimiser_step", adam_s, kAdamFlopPerElement * elements));
    out.Raw("stages", JoinArray(stages));

    MG_ASSIGN_OR_RETURN(double it_vgg,
                        LatentIterationSeconds(u, b, s.repeats, d));
    Setup mse_only = MakeSetup(model, d, s.views, false);
    MG_ASSIGN_OR_RETURN(double it_mse,
                        LatentIterationSeconds(mse_only, b, s.repeats, d));
    JsonObject it;
    it.Add("seconds_vgg", it_vgg)
        .Add("its_per_s_vgg", 1 / it_vgg)
        .Add("seconds_mse", it_mse)
        .Add("its_per_s_mse", 1 / it_mse);
    out.Raw("iteration", it.str());
    std::printf(
        "latent iteration (batch %lld): %.4f s with VGG (%.2f it/s), "
        "%.4f s MSE only (%.2f it/s)\n",
        static_cast<long long>(b), it_vgg, 1 / it_vgg, it_mse, 1 / it_mse);

    std::vector<std::string> photos;
    for (int views : s.photo_counts) {
      JsonObject p;
      p.Add("views", views);
      Setup m = MakeSetup(model, d, views, false);
      MG_ASSIGN_OR_RETURN(double sec_mse,
                          LatentIterationSeconds(m, 1, s.repeats, d));
      p.Add("seconds_mse", sec_mse);
      std::printf("  %2d views: %.4f s/it MSE", views, sec_mse);
      if (views <= s.vgg_max_views) {
        Setup v = MakeSetup(model, d, views, true);
        MG_ASSIGN_OR_RETURN(double sec_vgg,
                            LatentIterationSeconds(v, 1, s.repeats, d));
        p.Add("seconds_vgg", sec_vgg);
        std::printf(", %.4f s/it VGG", sec_vgg);
      }
      std::printf("\n");
      photos.push_back(p.str());
    }
    out.Raw("photos", JoinArray(photos));

    // Per-pixel iteration (renderer + MSE + Adam, the refinement stages'
    // work) against resolution, 7 views.
    std::vector<std::string> resolutions;
    for (int r : s.resolutions) {
      Setup p = MakeSetup(model, d, s.views, false, r);
      PixelMaps pixels(PixelMaps::ConstInit(r, d.F32()), PixelParam::kDirect);
      FitProblem problem;
      problem.groups.push_back(
          {"pixels", {pixels.variable()}, {Phase::kPixels}});
      problem.single_phase = Phase::kPixels;
      problem.evaluate = [&](Phase phase) {
        return (*p.loss)(p.renderer->RenderLinear(pixels.Encoded()), phase);
      };
      FitSettings fs;
      fs.stage = "pixels";
      fs.start = "const";
      fs.iterations = 1;
      FitContext ctx;
      ctx.job_start = Clock::now();
      MG_RETURN_IF_ERROR(RunFit(problem, fs, ctx).status());
      d.Sync();
      fs.iterations = s.repeats;
      const auto t0 = Clock::now();
      MG_RETURN_IF_ERROR(RunFit(problem, fs, ctx).status());
      d.Sync();
      const double sec =
          std::chrono::duration<double>(Clock::now() - t0).count() / s.repeats;
      JsonObject j;
      j.Add("resolution", r).Add("perpixel_seconds", sec);
      std::printf("  per-pixel %4d^2: %.4f s/it\n", r, sec);
      resolutions.push_back(j.str());
    }
    out.Raw("resolution_sweep", JoinArray(resolutions));

    if (s.job) {
      auto scaled = [&](int its) {
        return std::max(1, static_cast<int>(its * s.job_scale));
      };
      JsonObject job;
      job.Add("job_scale", s.job_scale)
          .Add("note",
               "latent jobs assembled from LatentProblem + RunFit on the "
               "device (--device-jobs times Reconstruct); specular start "
               "derived");
      struct JobSpec {
        const char* name;
        int trial, batch, iterations;
        double lr;
        OptimizerMode mode;
      };
      const JobSpec specs[] = {
          {"public", scaled(80), 1, scaled(1000), 0.02,
           OptimizerMode::kPublicFreshAdam},
          {"paper", 0, 2, scaled(2000), 0.01, OptimizerMode::kPublicFreshAdam}};
      for (const auto& j : specs) {
        const double estimate =
            (2 * j.trial + j.batch * j.iterations) / 2.0 * it_vgg;
        if (s.budget_s > 0 && elapsed() + estimate > s.budget_s) {
          job.Add(std::string(j.name) + "_skipped_estimate_s", estimate);
          std::printf("job %s skipped: estimated %.0f s exceeds the budget\n",
                      j.name, estimate);
          continue;
        }
        MG_ASSIGN_OR_RETURN(
            double sec,
            JobSeconds(u, j.trial, j.batch, j.iterations, j.lr, j.mode, d));
        job.Add(std::string(j.name) + "_seconds", sec);
        std::printf("job %s (trial %d x2, main %d x%d): %.1f s\n", j.name,
                    j.trial, j.iterations, j.batch, sec);
      }
      out.Raw("job", job.str());
    }
  } catch (const c10::Error& e) {
    return InternalError(std::string("throughput: ") +
                         e.what_without_backtrace());
  }
  out.Add("seconds", elapsed());
  std::ofstream f(out_dir + "/throughput.json");
  f << out.str() << "\n";
  if (!f) return InternalError("cannot write " + out_dir + "/throughput.json");
  return OkStatus();
}

}  // namespace mg::bench
