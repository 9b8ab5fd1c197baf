// Throughput: seconds and achieved GFLOP/s per stage of one latent
// iteration (generator, renderer, VGG, optimiser step) against the
// device's measured convolution throughput; iterations per second; how the
// cost grows with the number of photos and the resolution; optionally the
// time of whole public and paper jobs.
#pragma once

#include <string>
#include <vector>

#include "bench/mgbench/bench_model.h"
#include "core/engine/status.h"

namespace mg::bench {

struct ThroughputSettings {
  RandomModelSpec generator;   // working resolution = generator's
  std::string model_dir;       // real model instead of the random one
  std::string device = "cpu";  // "cuda", "cuda:1", ...
  int views = 7;
  int batch = 2;    // starts per iteration (the two inits)
  int repeats = 3;  // timed calls per measurement (median)
  std::vector<int> photo_counts = {1, 3, 7, 13, 25};
  int vgg_max_views = 7;  // VGG in the photo sweep up to this many
  std::vector<int> resolutions = {32, 64, 128, 256};  // per-pixel sweep
  bool job = false;      // also time whole public and paper jobs
  double job_scale = 1;  // on the jobs' iteration counts
  double budget_s = 0;   // skip job parts that would not fit; 0 = none
  int threads = 0;
};

ThroughputSettings QuickThroughput();
// 256^2 public-size generator, 7 views, VGG (the GPU measurement).
ThroughputSettings FullSizeThroughput();
// One full-size latent iteration of one start (the public code's unit of
// work, 13 s on this 2-core machine): stages and whole step, no sweeps.
ThroughputSettings IterationThroughput();

Status RunThroughput(const ThroughputSettings& settings,
                     const std::string& out_dir);

}  // namespace mg::bench
