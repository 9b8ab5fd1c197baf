#include "server/jobs/eta_calibration.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "core/engine/catch_all.h"
#include "core/engine/optim/reconstruct.h"

namespace mg::server {

namespace {

// The synthetic capture: a phone capture's usual photo count at the
// engine's working size, lit and seen from 17 cm as the capture guide
// (docs/capture-guide.md) asks, so a step costs what a real job's does.
constexpr int kViews = 7;
constexpr int kResolution = 256;
constexpr double kDistanceCm = 17.0;
constexpr double kMaterialSideCm = 7.0;
constexpr double kLightPower = 1500.0;
// The steps a calibration fit runs: the first ones pay for lazy
// initialisation (thread pools, the heap growing, a fresh process paging in
// LibTorch's kernels: the first calibration after a build timed 1.0 s a
// step, the next ones 0.11-0.13 s) and are not counted. Per-pixel steps are
// cheap and come first, so they warm the process and more of them even out
// a loaded machine; a public-size generator step takes 3-9 s here, so two
// keep start-up short.
struct StepCount {
  int warmup, timed;
};
constexpr StepCount kPixelSteps{2, 4}, kLatentSteps{1, 2};

Capture SyntheticCapture() {
  Capture c;
  torch::manual_seed(0);
  c.images = 0.2 + 0.6 * torch::rand({kViews, 3, kResolution, kResolution});
  auto opts = torch::TensorOptions().dtype(torch::kFloat64);
  // Cameras on a small circle above the material, the flash beside each.
  const torch::Tensor angle = torch::arange(kViews, opts) * (2 * M_PI / kViews);
  const torch::Tensor xy = torch::stack({angle.cos(), angle.sin()}, 1) * 2.0;
  c.lighting.camera_pos =
      torch::cat({xy, torch::full({kViews, 1}, kDistanceCm, opts)}, 1);
  c.lighting.light_pos = c.lighting.camera_pos.clone();
  c.lighting.light_power = torch::full({3}, kLightPower, opts);
  c.lighting.im_size_cm = kMaterialSideCm;
  for (int i = 0; i < kViews; ++i) c.names.push_back(std::to_string(i));
  return c;
}

class StepTimes : public ProgressSink {
 public:
  explicit StepTimes(int warmup) : warmup_(warmup) {}
  void OnProgress(const ProgressEvent& e) override {
    if (e.kind != ProgressKind::kStep || !(e.step_seconds > 0)) return;
    seconds_.push_back(e.step_seconds);
    resolution_ = e.resolution;
  }
  int resolution() const { return resolution_; }
  // The median of the steps after the warm-up (the lower one of an even
  // count): a step slowed by a page-in or a neighbour does not count;
  // < 0 when none was seen.
  double Median() const {
    if (static_cast<int>(seconds_.size()) <= warmup_) return -1;
    std::vector<double> timed(seconds_.begin() + warmup_, seconds_.end());
    const auto middle = timed.begin() + (timed.size() - 1) / 2;
    std::nth_element(timed.begin(), middle, timed.end());
    return *middle;
  }

 private:
  const int warmup_;
  std::vector<double> seconds_;
  int resolution_ = 0;
};

// Times a short fit of `method` and gives `eta` its step time. A
// generator fits at its own size, which may be smaller than the capture's.
StatusOr<double> TimeSteps(const Capture& capture, const Model* model,
                           Method method, EtaEstimator* eta) {
  ReconstructOptions o;
  o.method = method;
  o.init = InitMode::kMean;  // one start, no trial race, no derived start
  const StepCount steps =
      method == Method::kPerPixel ? kPixelSteps : kLatentSteps;
  o.iterations = steps.warmup + steps.timed;
  o.refine_resolutions = {0};
  o.working_resolution = kResolution;
  StepTimes times(steps.warmup);
  CancelToken never;
  MG_RETURN_IF_ERROR(Reconstruct(capture, model, o, &times, &never).status());
  const double median = times.Median();
  if (median < 0) return InternalError("the calibration fit reported no steps");
  eta->ObserveStep(method == Method::kPerPixel ? pb::PERPIXEL : pb::MATERIALGAN,
                   times.resolution(), median);
  return median;
}

StatusOr<StepCalibration> Calibrate(const Model* model, EtaEstimator* eta) {
  const auto begin = std::chrono::steady_clock::now();
  const Capture capture = SyntheticCapture();
  StepCalibration out;
  MG_ASSIGN_OR_RETURN(out.perpixel_step_s,
                      TimeSteps(capture, nullptr, Method::kPerPixel, eta));
  if (model != nullptr) {
    MG_ASSIGN_OR_RETURN(out.materialgan_step_s,
                        TimeSteps(capture, model, Method::kMaterialGan, eta));
  }
  out.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin)
          .count();
  return out;
}

}  // namespace

StatusOr<StepCalibration> CalibrateStepTimes(const Model* model,
                                             EtaEstimator* eta) {
  return CatchAll("timing steps for the ETA",
                  [&] { return Calibrate(model, eta); });
}

}  // namespace mg::server
