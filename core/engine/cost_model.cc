#include "core/engine/cost_model.h"

#include <algorithm>

#include "core/engine/optim/plan.h"

namespace mg {

namespace {

// Coefficients in bytes, fitted to peaks that mgcost measured in fresh
// processes (docs/reliability.md) and rounded up: the estimate must never
// be below a measured peak.
// Allocator arenas, thread scratch and the job's bookkeeping (measured:
// 8.5 MB for a 3-view 32^2 job).
constexpr double kFixedBytes = 32e6;
// Per photo pixel of every view: the float32 photos [N,3,H,W] held for the
// whole run plus the decode and stacking copies (measured: ~35).
constexpr double kPhotoPixelBytes = 40;
// Per-pixel fit, per pixel: renderer intermediates and their gradients per
// fitted view, maps, Adam moments and priors once (measured: 3630-3740
// bytes per pixel with 7 views at 256^2 and 512^2).
constexpr double kPixelViewBytes = 600;
constexpr double kPixelMapBytes = 400;
// Latent fit: generator activations (forward kept for backward) per
// channel-pixel per start, modulated weights per start, VGG-19 activations
// per view-pixel (a 3x3 conv stack to conv5 is ~300 floats per input pixel).
constexpr double kGeneratorActivationBytes = 64;
constexpr double kModulatedWeightBytes = 16;
constexpr double kVggViewPixelBytes = 4000;

double Square(double x) { return x * x; }

double StageBytes(const CostStage& s, const CostInput& in) {
  const double pixels = Square(s.resolution);
  double bytes = pixels * (kPixelViewBytes * static_cast<double>(in.fit_views) +
                           kPixelMapBytes * s.batch);
  if (s.latent && in.generator) {
    const auto& channels = in.generator->block_channels;
    double activations = 0, weights = 0;
    for (size_t b = 0; b < channels.size(); ++b) {
      const double side = double(4 << b);
      const double cin = channels[b > 0 ? b - 1 : 0];
      activations += channels[b] * Square(std::min(side, double(s.resolution)));
      weights += 9.0 * cin * channels[b] + 9.0 * Square(channels[b]);
    }
    bytes += s.batch * (kGeneratorActivationBytes * activations +
                        kModulatedWeightBytes * weights);
    bytes += kVggViewPixelBytes * s.vgg_views * pixels;
  }
  return bytes;
}

}  // namespace

CostEstimate EstimateCost(const CostInput& in) {
  CostEstimate e;
  double peak_stage = 0;
  for (const CostStage& s : in.stages) {
    const double bytes = StageBytes(s, in);
    if (bytes > peak_stage) {
      peak_stage = bytes;
      e.peak_stage = s.name;
    }
    e.work +=
        double(s.steps) * s.batch * double(in.fit_views) * Square(s.resolution);
  }
  const double photos =
      kPhotoPixelBytes * double(in.views) * Square(double(in.photo_side));
  e.peak_bytes = static_cast<int64_t>(kFixedBytes + photos + peak_stage);
  e.fit_bytes = static_cast<int64_t>(peak_stage);
  if (e.peak_stage.empty() || photos > peak_stage) e.peak_stage = "decode";
  return e;
}

std::vector<CostStage> StagesFor(const ReconstructOptions& options,
                                 const Model* model, int64_t fit_views,
                                 int64_t photo_side) {
  PlanFacts facts = PlanFactsOf(model);
  facts.photos = static_cast<int>(fit_views);
  facts.photo_resolution = static_cast<int>(photo_side);
  StatusOr<ReconstructionPlan> plan = BuildPlan(options, facts);
  std::vector<CostStage> stages;
  if (!plan.ok()) return stages;
  for (const PlanStage& s : plan->stages) {
    const int vgg =
        !s.loss.vgg ? 0
        : s.loss.vgg_views > 0
            ? static_cast<int>(std::min<int64_t>(s.loss.vgg_views, fit_views))
            : static_cast<int>(fit_views);
    stages.push_back({s.name, s.variables == WorkKind::kLatent, s.resolution,
                      s.batch(), vgg, s.stop.max_steps});
  }
  return stages;
}

}  // namespace mg
