// Google Benchmark of the MaterialGAN generator: synthesis forward, and
// forward + backward to W+ and the noise maps (weights frozen), at the
// public configuration (256^2, 9 channels, random weights) and the tiny
// test one (32^2, 64 channels). GFLOP/s comes from an analytic count of the
// multiply-adds (2 FLOPs each) the implementation executes: 3x3 convs, the
// up-convs as four 3x3 output phases (transposed conv and blur folded, so a
// 3x3 conv at the output resolution), ToRGBs and the skip upsampling. The
// backward pass computes input gradients only, which cost as much as the
// forward convolutions, so forward + backward counts 2x the forward.
// Threads: MG_BENCH_THREADS (default: all cores).
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <cstdlib>
#include <map>
#include <memory>

#include "core/engine/stylegan2/generator.h"
#include "core/engine/stylegan2/random_weights.h"

namespace {

using mg::stylegan2::Architecture;
using mg::stylegan2::Generator;
using mg::stylegan2::RandomGeneratorConfig;

RandomGeneratorConfig Config(int which) {
  RandomGeneratorConfig c;  // 0: public 256^2, 512 max, 9 channels
  if (which == 1) {
    c.resolution = 32;
    c.max_channels = 64;
  }
  return c;
}

const char* ConfigName(int which) {
  return which == 0 ? "public256" : "tiny32";
}

std::shared_ptr<Generator> GetGenerator(int which) {
  static std::map<int, std::shared_ptr<Generator>> cache;
  auto& g = cache[which];
  if (!g)
    g = *Generator::FromStateDict(
        mg::stylegan2::RandomStateDict(Config(which)));
  return g;
}

// Forward FLOPs of one synthesis pass for one sample.
double SynthesisFlops(const Architecture& a) {
  double flops = 0;
  const double c = a.image_channels;
  for (size_t b = 0; b < a.block_channels.size(); ++b) {
    const double r = double(4 << b), ch = a.block_channels[b];
    const double cin = b == 0 ? ch : a.block_channels[b - 1];
    if (b > 0) {
      flops += 2 * 9 * cin * ch * r * r;  // up-conv phases
      flops += 2 * 4 * c * r * r;         // skip upfirdn taps
    }
    flops += 2 * 9 * ch * ch * r * r;  // layer0 or the block's second conv
    flops += 2 * ch * c * r * r;       // ToRGB
  }
  return flops;
}

void Inputs(const Generator& g, int64_t batch, bool grad, torch::Tensor* wplus,
            std::vector<torch::Tensor>* noise) {
  torch::manual_seed(0);
  *wplus = (g.MeanLatent().repeat({batch, 1, 1}) +
            0.3 * torch::randn(
                      {batch, g.architecture().num_ws, g.architecture().w_dim}))
               .requires_grad_(grad);
  *noise = g.ZeroNoise(batch);
  for (auto& n : *noise) n = torch::randn(n.sizes()).requires_grad_(grad);
}

void SetThreads() {
  static bool done = false;
  if (done) return;
  done = true;
  const char* env = std::getenv("MG_BENCH_THREADS");
  const int n = env ? std::atoi(env) : 0;
  if (n > 0) torch::set_num_threads(n);
}

void BM_SynthesisForward(benchmark::State& state) {
  SetThreads();
  const int which = static_cast<int>(state.range(0));
  const int64_t batch = state.range(1);
  auto g = GetGenerator(which);
  torch::Tensor wplus;
  std::vector<torch::Tensor> noise;
  Inputs(*g, batch, false, &wplus, &noise);
  torch::NoGradGuard no_grad;
  for (auto _ : state) {
    benchmark::DoNotOptimize(g->Synthesis(wplus, noise).data_ptr());
  }
  state.SetLabel(std::string(ConfigName(which)) +
                 " B=" + std::to_string(batch));
  state.counters["GFLOP/s"] =
      benchmark::Counter(SynthesisFlops(g->architecture()) * batch * 1e-9,
                         benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = torch::get_num_threads();
}

void BM_SynthesisForwardBackward(benchmark::State& state) {
  SetThreads();
  const int which = static_cast<int>(state.range(0));
  const int64_t batch = state.range(1);
  auto g = GetGenerator(which);
  torch::Tensor wplus;
  std::vector<torch::Tensor> noise;
  Inputs(*g, batch, true, &wplus, &noise);
  for (auto _ : state) {
    g->Synthesis(wplus, noise).square().mean().backward();
    benchmark::DoNotOptimize(wplus.grad().data_ptr());
    wplus.mutable_grad().reset();
    for (auto& n : noise) n.mutable_grad().reset();
  }
  state.SetLabel(std::string(ConfigName(which)) +
                 " B=" + std::to_string(batch));
  state.counters["GFLOP/s"] =
      benchmark::Counter(2 * SynthesisFlops(g->architecture()) * batch * 1e-9,
                         benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = torch::get_num_threads();
}

// Args: {config (0 public, 1 tiny), batch}.
BENCHMARK(BM_SynthesisForward)
    ->Args({1, 1})
    ->Args({1, 2})
    ->Args({0, 1})
    ->Args({0, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_SynthesisForwardBackward)
    ->Args({1, 1})
    ->Args({1, 2})
    ->Args({0, 1})
    ->Args({0, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
