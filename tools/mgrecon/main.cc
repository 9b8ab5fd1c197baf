// mgrecon: reconstruct SVBRDF maps from a registered capture.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <map>

#include "core/engine/device.h"
#include "core/engine/optim/reconstruct.h"
#include "core/engine/threads.h"
#include "core/io/capture_io.h"
#include "core/io/result_writer.h"
#include "generated/version.h"
#include "tools/mgrecon/progress_printer.h"

namespace {

template <typename T>
CLI::Transformer Choice(const std::map<std::string, T>& m) {
  return CLI::Transformer(m, CLI::ignore_case);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Reconstruct SVBRDF maps (MaterialGAN or per-pixel) from a "
      "registered capture"};
  std::string capture_dir, model_path, out_dir, method_name;
  std::string init_name = "adaptive", device_name = "cpu";
  int iterations = 0, resolution = 0, threads = 0;
  bool adaptive = false, public_mode = false, dry_run = false;
  std::vector<int> refine;
  mg::ReconstructOptions o;
  std::string optimizer_name = "adam", schedule_name = "alternate";
  app.add_option("--capture", capture_dir, "capture folder or JSON")
      ->required();
  app.add_option("--model", model_path, "model directory or materialgan.pth");
  app.add_option("--out", out_dir, "output folder")->required();
  app.add_option("--method", method_name,
                 "materialgan|perpixel (default: materialgan with --model)")
      ->check(CLI::IsMember({"materialgan", "perpixel"}));
  std::vector<std::string> init_names;
  std::string init_help = "start selection:";
  for (const auto& m : mg::InitModes()) {
    init_names.push_back(m.name);
    init_help += std::string("\n  ") + m.name + ": " + m.description;
  }
  app.add_option("--init", init_name, init_help)
      ->check(CLI::IsMember(init_names));
  app.add_option("--iterations", iterations,
                 "main-run steps per start (default: adaptive stopping)");
  app.add_flag("--adaptive", adaptive, "stop when the loss stops improving");
  app.add_option("--max-iterations", o.max_iterations, "adaptive cap");
  app.add_option("--min-iterations", o.min_iterations, "adaptive floor");
  app.add_option("--time-budget", o.time_budget_s, "seconds (0 = none)");
  app.add_option("--resolution", resolution,
                 "output resolution: refine by doublings up to it (default: "
                 "the photos' size, at most 1024)");
  app.add_option("--refine", refine,
                 "refinement resolutions, e.g. 512,1024; 0 = none (default: "
                 "doublings up to the photos' size, at most 1024)")
      ->delimiter(',');
  app.add_flag("--dry-run", dry_run,
               "print the plan and its estimated cost, run nothing");
  app.add_option("--working-resolution", o.working_resolution,
                 "per-pixel working size (materialgan: the generator's)");
  app.add_option("--holdout", o.holdout, "leave the last K photos out");
  app.add_option("--lr", o.lr, "latent step size");
  app.add_option("--pixel-lr", o.pixel_lr, "per-pixel step size");
  app.add_option("--normal-prior", o.pixel_normal_prior, "per-pixel");
  app.add_option("--smoothness", o.pixel_smoothness, "per-pixel TV");
  app.add_option("--optimizer", optimizer_name, "adam|public (fresh Adam)")
      ->check(CLI::IsMember({"adam", "public"}));
  app.add_option("--schedule", schedule_name, "alternate|sequential|joint")
      ->check(CLI::IsMember({"alternate", "sequential", "joint"}));
  app.add_option("--phase-steps", o.phase_steps, "K of the alternation");
  app.add_option("--vgg-weight", o.vgg_weight, "lambda of the VGG term");
  app.add_option("--trial-iterations", o.trial_iterations, "start trials");
  app.add_option("--vgg-views", o.vgg_views,
                 "views sampled per step for the VGG term (0 = all)");
  app.add_option("--refine-iterations", o.refine_iterations, "per stage");
  app.add_flag("--polish", o.refine_at_working,
               "per-pixel polish at the working resolution");
  app.add_flag("--optimize-light", o.optimize_light, "fit the light power");
  app.add_option("--grad-clip", o.grad_clip, "gradient norm limit (0 = off)");
  app.add_option("--seed", o.seed, "random seed");
  app.add_option("--cache-dir", o.cache_dir, "derived-start cache");
  app.add_option("--checkpoint", o.checkpoint_path, "resume file");
  app.add_option("--threads", threads, "LibTorch threads (0 = all)");
  app.add_option("--device", device_name, "cpu, cuda or cuda:N");
  app.add_flag("--public", public_mode,
               "public code's behaviour: fresh Adam each step, lr 0.02, "
               "1000 iterations, public start selection, 8-bit hand-offs");
  app.set_version_flag("--version", std::string("mgrecon ") + mg::kVersion);
  CLI11_PARSE(app, argc, argv);

  auto device = mg::ParseDevice(device_name);
  if (!device.ok()) {
    std::fprintf(stderr, "mgrecon: %s\n", device.status().ToString().c_str());
    return 2;
  }
  o.device = *device;
  mg::SetEngineThreads(threads);
  if (method_name.empty())
    method_name = model_path.empty() ? "perpixel" : "materialgan";
  o.method = method_name == "perpixel" ? mg::Method::kPerPixel
                                       : mg::Method::kMaterialGan;
  o.init = *mg::ParseInitMode(init_name);
  if (o.method == mg::Method::kPerPixel && o.init != mg::InitMode::kRandom)
    o.init = mg::InitMode::kConst;
  o.optimizer = optimizer_name == "public" ? mg::OptimizerMode::kPublicFreshAdam
                                           : mg::OptimizerMode::kAdam;
  o.schedule = schedule_name == "joint"        ? mg::PhaseSchedule::kJoint
               : schedule_name == "sequential" ? mg::PhaseSchedule::kSequential
                                               : mg::PhaseSchedule::kAlternate;
  if (public_mode) {
    o.public_mode = true;
    o.optimizer = mg::kPublicDefaults.optimizer;
    o.lr = mg::kPublicDefaults.lr;
    o.adam_beta1 = mg::kPublicDefaults.adam_beta1;
    o.trial_iterations = mg::kPublicDefaults.trial_iterations;
    o.refine_iterations = mg::kPublicDefaults.refine_iterations;
    o.refine_lr = mg::kPublicDefaults.refine_lr;
    if (o.method == mg::Method::kMaterialGan) o.init = mg::InitMode::kPublic;
    if (iterations <= 0) iterations = mg::kPublicDefaults.iterations;
  }
  o.iterations = adaptive ? 0 : iterations;
  o.refine_resolutions = refine;
  o.output_resolution = resolution;
  if (o.cache_dir.empty()) o.cache_dir = out_dir + "/.cache";

  auto capture = mg::LoadCapture(capture_dir);
  if (!capture.ok()) {
    std::fprintf(stderr, "mgrecon: %s\n", capture.status().ToString().c_str());
    return 2;
  }
  mg::Model model;
  if (!model_path.empty()) {
    auto loaded = mg::LoadModel(model_path);
    if (!loaded.ok()) {
      std::fprintf(stderr, "mgrecon: %s\n", loaded.status().ToString().c_str());
      return 2;
    }
    model = std::move(loaded).value();
  }
  if (dry_run) {
    auto plan = mg::BuildPlan(
        o, mg::FactsFor(*capture, model_path.empty() ? nullptr : &model, o));
    if (!plan.ok()) {
      std::fprintf(stderr, "mgrecon: %s\n", plan.status().ToString().c_str());
      return 2;
    }
    std::printf("%s", plan->ToText().c_str());
    return 0;
  }
  mg::ProgressPrinter printer;
  auto result = mg::Reconstruct(*capture, model_path.empty() ? nullptr : &model,
                                o, &printer, nullptr);
  if (!result.ok()) {
    std::fprintf(stderr, "mgrecon: %s\n", result.status().ToString().c_str());
    return 1;
  }
  if (auto st = mg::WriteReconstruction(*result, out_dir); !st.ok()) {
    std::fprintf(stderr, "mgrecon: %s\n", st.ToString().c_str());
    return 1;
  }
  std::fprintf(stderr,
               "mgrecon: %s start=%s iterations=%d mse=%.6g total=%.6g "
               "%.1fs -> %s\n",
               method_name.c_str(), result->start.c_str(), result->iterations,
               result->final_mse, result->final_total, result->seconds,
               out_dir.c_str());
  if (result->heldout_rmse >= 0)
    std::fprintf(stderr, "mgrecon: held-out RMSE %.5f over %d views\n",
                 result->heldout_rmse, o.holdout);
  return 0;
}
