// mgbench: error against wall-clock time for a matrix of configurations and
// scenes, throughput, numerical stability and skip measurements.
// See docs/benchmarks.md.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>

#include "bench/mgbench/device_jobs.h"
#include "bench/mgbench/flags.h"
#include "bench/mgbench/matrix.h"
#include "bench/mgbench/skips.h"
#include "bench/mgbench/stability.h"
#include "bench/mgbench/tf32_error.h"
#include "bench/mgbench/throughput.h"
#include "core/engine/device.h"
#include "generated/version.h"

namespace {

constexpr char kUsage[] = R"(mgbench --out DIR [mode...] [options]
Modes (any combination; --quick when none is given):
  --quick        error-vs-time matrix: 64^2 scenes and random generator,
                 every iteration count x0.1 -> DIR/bench.json (+ plots;
                 --full-size: 256^2 scenes, public-size random generator)
  --full         the matrix at 256^2 with the public budgets
  --throughput   per-stage time and GFLOP/s, photos and resolution sweeps
                 -> DIR/throughput.json (--full-size: 256^2 public generator,
                 --iteration: only one 256^2 step of one start, 7 views,
                 --job: also time whole public and paper jobs)
  --stability    extreme maps, lights, learning rates, float32 vs float64
                 -> DIR/stability.json
  --skips        what each skip saves and costs -> DIR/skips.json
  --device-jobs  the default, public and paper jobs through Reconstruct on a
                 synthetic capture at --res (default 512), or with --scenes
                 cards-blue the capture at its own size, on --device, plus
                 the preview -> DIR/device_jobs.json, rewritten after each
                 job (scripts/gpu-bench)
  --tf32-error   generator, VGG and renderer on --device with TF32 off and
                 on against the CPU (float64 renderer), and the forward
                 pass's speed -> DIR/tf32_error.json (scripts/gpu-bench)
Options:
  --scale F          common factor on every iteration count (matrix, skips)
  --res N            scene (and random generator) resolution
  --gen-res N        random generator's resolution (matrix)
  --gen-channels N   random generator's max channels
  --vgg              attach a random VGG-19 in quick mode
  --model DIR        a trained model directory instead of random weights
  --cards DIR        the cards-blue capture (default: samples/cards-blue)
  --scenes LIST      e.g. manifold-1,diffuse,glossy,metallic,normals,
                     stochastic,cards-blue
  --configs LIST     public,public-persistent,public-novgg,paper,
                     paper-persistent,adaptive,adaptive-novgg,perpixel;
                     NAME+key=value+... changes options of NAME (e.g.
                     adaptive+lr=0.05+schedule=joint; keys: optimizer,
                     schedule, decay, phase-steps, lr, lr-final, warmup,
                     noise-lr, beta1, trials, min, max, window, tol, val,
                     val-min, val-tol, patience, val-window, halvings,
                     halving-window, last, vgg-views, polish;
                     min/window/tol: the training-loss stop)
  --snapshot-every N steps between error points
  --device D         cpu, cuda or cuda:N (matrix jobs and throughput)
  --budget-s S       throughput: skip jobs that would not fit
  --threads N        LibTorch threads (default: all hardware threads; 1
                     for --quick, whose tiny tensors are latency-bound)
  --help             this text
  --version          the version
)";

std::string DefaultCards() {
  for (const char* p :
       {"samples/cards-blue", MG_BENCH_SOURCE_DIR "/samples/cards-blue"})
    if (std::filesystem::exists(std::string(p) + "/camera_pos.txt")) return p;
  return "";
}

int Fail(const mg::Status& s) {
  std::fprintf(stderr, "mgbench: %s\n", s.ToString().c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mg::bench;
  auto flags = Flags::Parse(
      argc, argv,
      {"quick", "full", "throughput", "stability", "skips", "device-jobs",
       "tf32-error", "full-size", "iteration", "job", "vgg", "help", "version"},
      {"out", "scale", "res", "gen-res", "gen-channels", "model", "cards",
       "scenes", "configs", "snapshot-every", "device", "budget-s", "threads"});
  if (!flags.ok()) {
    std::fprintf(stderr, "mgbench: %s\n%s", flags.status().ToString().c_str(),
                 kUsage);
    return 2;
  }
  const Flags& f = *flags;
  if (f.Has("help")) {
    std::printf("%s", kUsage);
    return 0;
  }
  if (f.Has("version")) {
    std::printf("mgbench %s\n", mg::kVersion);
    return 0;
  }
  if (!f.Has("out")) {
    std::fprintf(stderr, "mgbench: --out DIR is required\n%s", kUsage);
    return 2;
  }
  const std::string out = f.Get("out", "");
  const std::string device_name = f.Get("device", "cpu");
  auto device = mg::ParseDevice(device_name);
  if (!device.ok()) {
    std::fprintf(stderr, "mgbench: %s\n", device.status().ToString().c_str());
    return 2;
  }
  auto threads = f.GetInt("threads", 0);
  auto scale = f.GetDouble("scale", -1);
  auto res = f.GetInt("res", 0);
  auto channels = f.GetInt("gen-channels", 0);
  auto gen_res = f.GetInt("gen-res", 0);
  auto every = f.GetInt("snapshot-every", 0);
  auto budget = f.GetDouble("budget-s", 0);
  for (const mg::Status& s :
       {threads.status(), scale.status(), res.status(), channels.status(),
        gen_res.status(), every.status(), budget.status()})
    if (!s.ok()) return Fail(s);
  const int hardware = static_cast<int>(std::thread::hardware_concurrency());
  const int n_threads = *threads > 0 ? *threads : hardware;
  // The quick matrix is tiny tensors, latency-bound: on a shared 2-core
  // machine one thread ran a 16^2 public job 17x faster than two (see
  // docs/benchmarks.md), so it is the quick default.
  const int quick_threads = *threads > 0 ? *threads : 1;

  const bool any_mode = f.Has("quick") || f.Has("full") ||
                        f.Has("throughput") || f.Has("stability") ||
                        f.Has("skips") || f.Has("device-jobs") ||
                        f.Has("tf32-error");
  if (f.Has("quick") || f.Has("full") || !any_mode) {
    MatrixSettings m = f.Has("full") ? FullMatrix() : QuickMatrix();
    if (f.Has("full-size")) {
      m.generator = PublicSizeSpec();
      m.scene_resolution = m.generator.resolution;
    }
    if (!f.Has("full")) m.generator.vgg = f.Has("vgg");
    if (*scale > 0) m.scale = *scale;
    if (*res > 0) m.scene_resolution = m.generator.resolution = *res;
    if (*gen_res > 0) m.generator.resolution = *gen_res;
    if (*channels > 0) m.generator.max_channels = *channels;
    if (*every > 0) m.snapshot_every = *every;
    m.model_dir = f.Get("model", "");
    m.cards_dir = f.Get("cards", DefaultCards());
    m.scenes = f.Get("scenes", m.scenes);
    m.configs = f.Get("configs", m.configs);
    if (m.configs.empty() && !m.generator.vgg && m.model_dir.empty()) {
      // Without VGG the -novgg variants repeat their base configs.
      m.configs =
          "public,public-persistent,paper,paper-persistent,adaptive,"
          "perpixel";
    }
    m.threads = f.Has("full") ? n_threads : quick_threads;
    m.device = *device;
    if (auto s = RunMatrix(m, out); !s.ok()) return Fail(s);
  }
  if (f.Has("throughput")) {
    ThroughputSettings t = f.Has("iteration")   ? IterationThroughput()
                           : f.Has("full-size") ? FullSizeThroughput()
                                                : QuickThroughput();
    if (*res > 0) t.generator.resolution = *res;
    if (*channels > 0) t.generator.max_channels = *channels;
    t.model_dir = f.Get("model", "");
    t.device = device_name;
    t.job = f.Has("job");
    t.budget_s = *budget;
    if (*scale > 0) t.job_scale = *scale;
    t.threads = n_threads;
    if (auto s = RunThroughput(t, out); !s.ok()) return Fail(s);
  }
  if (f.Has("stability")) {
    StabilitySettings st;
    if (*res > 0) st.resolution = *res;
    if (*scale > 0) st.iterations = std::max(1, static_cast<int>(600 * *scale));
    st.threads = n_threads;
    if (auto s = RunStability(st, out); !s.ok()) return Fail(s);
  }
  if (f.Has("skips")) {
    SkipSettings sk;
    sk.generator = QuickMatrix().generator;
    if (*scale > 0) sk.scale = *scale;
    if (*res > 0) sk.resolution = *res;
    if (*channels > 0) sk.generator.max_channels = *channels;
    sk.model_dir = f.Get("model", "");
    sk.threads = n_threads;
    if (auto s = RunSkips(sk, out); !s.ok()) return Fail(s);
  }
  if (f.Has("device-jobs")) {
    DeviceJobSettings d;
    d.device = *device;
    d.model_dir = f.Get("model", "");
    if (*res > 0) d.photo_resolution = *res;
    if (*gen_res > 0) d.generator.resolution = *gen_res;
    if (*channels > 0) d.generator.max_channels = *channels;
    if (*every > 0) d.snapshot_every = *every;
    if (*scale > 0) d.scale = *scale;
    d.configs = f.Get("configs", d.configs);
    d.scene = f.Get("scenes", d.scene);
    d.cards_dir = f.Get("cards", DefaultCards());
    d.threads = n_threads;
    if (auto s = RunDeviceJobs(d, out); !s.ok()) return Fail(s);
  }
  if (f.Has("tf32-error")) {
    Tf32Settings t;
    t.device = *device;
    t.model_dir = f.Get("model", "");
    t.generator = FullSizeGenerator();
    if (*gen_res > 0) t.generator.resolution = *gen_res;
    if (*channels > 0) t.generator.max_channels = *channels;
    if (auto s = RunTf32Error(t, out); !s.ok()) return Fail(s);
  }
  return 0;
}
