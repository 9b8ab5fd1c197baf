// mgmodel: inspect a MaterialGAN model and generate materials from it.
//   mgmodel info DIR|FILE.pth
//   mgmodel generate --model M --latent W.pt [--noise N.pt] --out DIR [--raw F]
//   mgmodel sample --model M --out DIR [--count 8] [--seed 0]
//   mgmodel morph A.pt B.pt --model M --steps K --out DIR
#include <CLI/CLI.hpp>

#include "core/engine/threads.h"
#include "generated/version.h"
#include "tools/mgmodel/commands.h"

int main(int argc, char** argv) {
  CLI::App app{"Inspect a MaterialGAN model; generate, sample and morph."};
  app.require_subcommand(1);
  int threads = 0;
  app.add_option("--threads", threads, "LibTorch threads (default: all cores)");

  std::string info_model;
  auto* info = app.add_subcommand("info", "manifest and inferred architecture");
  info->add_option("model", info_model, "model directory or .pth")->required();

  mgmodel::GenerateArgs gen;
  auto* generate = app.add_subcommand("generate", "maps for a given W+");
  generate->add_option("--model", gen.model, "model directory or .pth")
      ->required();
  generate->add_option("--latent", gen.latent, "W+ file [1,L,w]")->required();
  generate->add_option("--noise", gen.noise, "noise list file (default zero)");
  generate->add_option("--out", gen.out, "output directory")->required();
  generate->add_option("--raw", gen.raw,
                       "also write the unclamped CxHxW float32 LE output");

  mgmodel::SampleArgs smp;
  auto* sample = app.add_subcommand("sample", "random materials + mosaic");
  sample->add_option("--model", smp.model, "model directory or .pth")
      ->required();
  sample->add_option("--out", smp.out, "output directory")->required();
  sample->add_option("--count", smp.count, "number of materials");
  sample->add_option("--seed", smp.seed, "random seed");
  sample->add_flag("--zero-noise", smp.zero_noise, "zero noise maps");
  sample->add_option("--light-power", smp.light_power, "flash power");

  mgmodel::MorphArgs mor;
  auto* morph = app.add_subcommand("morph", "interpolate two W+ latents");
  morph->add_option("a", mor.a, "first W+ file")->required();
  morph->add_option("b", mor.b, "second W+ file")->required();
  morph->add_option("--model", mor.model, "model directory or .pth")
      ->required();
  morph->add_option("--steps", mor.steps, "number of materials (>= 2)");
  morph->add_option("--noise-a", mor.noise_a, "noise of A (default zero)");
  morph->add_option("--noise-b", mor.noise_b, "noise of B (default zero)");
  morph->add_option("--out", mor.out, "output directory")->required();
  morph->add_option("--light-power", mor.light_power, "flash power");

  app.set_version_flag("--version", std::string("mgmodel ") + mg::kVersion);
  CLI11_PARSE(app, argc, argv);
  mg::SetEngineThreads(threads);
  try {
    if (*info) return mgmodel::Info(info_model);
    if (*generate) return mgmodel::Generate(gen);
    if (*sample) return mgmodel::Sample(smp);
    return mgmodel::Morph(mor);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mgmodel: %s\n", e.what());
    return 1;
  }
}
