// Benchmark scenes: photos with known lighting, some views held out, and
// the true maps where the scene is synthetic.
#pragma once

#include <torch/types.h>

#include <string>
#include <vector>

#include "core/engine/capture.h"
#include "core/engine/model.h"
#include "core/engine/status.h"

namespace mg::bench {

struct Scene {
  std::string name;  // "manifold-1", "diffuse", ..., "cards-blue"
  std::string kind;  // "in-manifold", "procedural", "capture"
  Capture capture;   // all views; the last `holdout` are held out
  int holdout = 2;
  torch::Tensor truth;  // [1,9,R,R] encoded maps; undefined for captures
};

// `n` collocated flash/camera positions ~17 cm above a 6.848 cm square on a
// golden-angle spiral of radius <= 3.5 cm (the layout of cards-blue).
Lighting SpiralLights(int64_t n, double power = 1500);

// Photos of `maps` [1,9,R,R] rendered under `lighting` (gamma-encoded).
Capture RenderScene(const torch::Tensor& maps, const Lighting& lighting);

// Maps of a random latent and random noise of `model` (halfway between the
// mean and a random w, so the scene is reachable), clamped as the optimiser
// clamps them.
Scene InManifoldScene(const Model& model, uint64_t seed, int views);

// Materials outside the generator: "diffuse", "glossy", "metallic",
// "normals", "stochastic".
std::vector<std::string> ProceduralKinds();
StatusOr<Scene> ProceduralScene(const std::string& kind, int64_t res, int views,
                                uint64_t seed);

// Encoded [1,9,R,R] maps of a procedural kind.
StatusOr<torch::Tensor> ProceduralMaps(const std::string& kind, int64_t res,
                                       uint64_t seed);

#ifdef MG_BENCH_IO
// The registered cards-blue capture (photos at `res`; 0: their own size),
// last 2 held out.
StatusOr<Scene> CaptureScene(const std::string& dir, int64_t res);
#endif

}  // namespace mg::bench
