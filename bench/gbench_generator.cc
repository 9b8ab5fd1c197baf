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
#include <string>
#include <vector>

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

void SetThreads() {
  static bool done = false;
  if (done) return;
  done = true;
  const char* env = std::getenv("MG_BENCH_THREADS");
  const int n = env ? std::atoi(env) : 0;
  if (n > 0) torch::set_num_threads(n);
}

// The generator and seeded inputs for a benchmark's {config, batch} args.
struct Setup {
  int which = 0;
  int64_t batch = 0;
  std::shared_ptr<Generator> g;
  torch::Tensor wplus;
  std::vector<torch::Tensor> noise;
};

// `grad`: W+ and the noise maps are leaves that collect gradients.
Setup MakeSetup(const benchmark::State& state, bool grad) {
  SetThreads();
  Setup s;
  s.which = static_cast<int>(state.range(0));
  s.batch = state.range(1);
  s.g = GetGenerator(s.which);
  const Architecture& a = s.g->architecture();
  torch::manual_seed(0);
  s.wplus = (s.g->MeanLatent().repeat({s.batch, 1, 1}) +
             0.3 * torch::randn({s.batch, a.num_ws, a.w_dim}))
                .requires_grad_(grad);
  s.noise = s.g->ZeroNoise(s.batch);
  for (auto& n : s.noise) n = torch::randn(n.sizes()).requires_grad_(grad);
  return s;
}

// `passes`: how many forward passes' worth of FLOPs one iteration runs.
void Report(const Setup& s, double passes, benchmark::State& state) {
  state.SetLabel(std::string(ConfigName(s.which)) +
                 " B=" + std::to_string(s.batch));
  state.counters["GFLOP/s"] = benchmark::Counter(
      passes * SynthesisFlops(s.g->architecture()) * s.batch * 1e-9,
      benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = torch::get_num_threads();
}

void BM_SynthesisForward(benchmark::State& state) {
  const Setup s = MakeSetup(state, /*grad=*/false);
  torch::NoGradGuard no_grad;
  for (auto _ : state) {
    benchmark::DoNotOptimize(s.g->Synthesis(s.wplus, s.noise).data_ptr());
  }
  Report(s, 1, state);
}

void BM_SynthesisForwardBackward(benchmark::State& state) {
  Setup s = MakeSetup(state, /*grad=*/true);
  for (auto _ : state) {
    s.g->Synthesis(s.wplus, s.noise).square().mean().backward();
    benchmark::DoNotOptimize(s.wplus.grad().data_ptr());
    s.wplus.mutable_grad().reset();
    for (auto& n : s.noise) n.mutable_grad().reset();
  }
  Report(s, 2, state);
}

// Args: {config (0 public, 1 tiny), batch}, tiny first.
void ConfigsAndBatches(benchmark::internal::Benchmark* b) {
  for (int which : {1, 0}) {
    for (int batch : {1, 2}) b->Args({which, batch});
  }
  b->Unit(benchmark::kMillisecond)->UseRealTime();
}
BENCHMARK(BM_SynthesisForward)->Apply(ConfigsAndBatches);
BENCHMARK(BM_SynthesisForwardBackward)->Apply(ConfigsAndBatches);

}  // namespace

BENCHMARK_MAIN();
