// Google Benchmark: flash renderer forward + backward, 7 views, float32.
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <cmath>
#include <cstdlib>

#include "core/engine/flash_renderer.h"
#include "core/engine/threads.h"

namespace {

// Seven collocated flashes ~17 cm above a 6.8 cm square, like a phone
// capture: one near the centre, six on a ring.
mg::Lighting SevenFlashes() {
  auto pos = torch::empty({7, 3}, torch::kFloat64);
  for (int i = 0; i < 7; ++i) {
    const double a = 2 * M_PI * i / 6, r = i == 0 ? 0.3 : 2.5;
    pos[i][0] = r * std::cos(a);
    pos[i][1] = r * std::sin(a);
    pos[i][2] = 16.5 + 0.3 * i;
  }
  mg::Lighting l;
  l.camera_pos = pos;
  l.light_pos = pos.clone();
  l.light_power = torch::full({3}, 1500.0, torch::kFloat64);
  l.im_size_cm = 6.848;
  return l;
}

void BM_RenderForwardBackward(benchmark::State& state) {
  const int64_t res = state.range(0);
  const mg::FlashRenderer renderer(SevenFlashes(), res, torch::kFloat32);
  auto maps = (torch::rand({1, 9, res, res}) * 2 - 1).requires_grad_(true);
  const auto target = torch::rand({1, 7, 3, res, res});
  for (auto _ : state) {
    maps.mutable_grad() = torch::Tensor();
    const auto loss = (renderer.Render(maps) - target).abs().mean();
    loss.backward();
    benchmark::DoNotOptimize(maps.grad().data_ptr());
  }
  state.counters["pixels_per_s"] = benchmark::Counter(
      static_cast<double>(7 * res * res * state.iterations()),
      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderForwardBackward)
    ->Arg(256)
    ->Arg(1024)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  // MG_THREADS sets LibTorch's intra-op threads (default: all cores).
  const char* threads = std::getenv("MG_THREADS");
  mg::SetEngineThreads(threads ? std::atoi(threads) : 0);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
