// Adam over one group of leaf tensors. kAdam keeps its moments across steps;
// kPublicFreshAdam reproduces the public code, which builds a new Adam every
// step, so each step is Adam's first: p -= lr * g / (|g| + eps).
#pragma once

#include <torch/types.h>

#include <vector>

#include "core/engine/optim/modes.h"

namespace mg {

class AdamGroup {
 public:
  // `beta1` is the first-moment (momentum) decay of the persistent mode.
  AdamGroup(std::vector<torch::Tensor> params, double lr, OptimizerMode mode,
            double beta1 = kTorchAdamBeta1);

  // Applies one step from the params' .grad() at lr() x `lr_scale` (a
  // schedule's factor, so lr() stays the base rate checkpoints keep); `clip`
  // > 0 rescales each batch row's gradient so its norm over the group is at
  // most `clip`.
  void Step(double clip = 0, double lr_scale = 1);
  // Adam state, for non-finite recovery and checkpoints.
  std::vector<torch::Tensor> State() const;
  void SetState(const std::vector<torch::Tensor>& state);

  double lr() const { return lr_; }
  void set_lr(double lr) { lr_ = lr; }
  const std::vector<torch::Tensor>& params() const { return params_; }

 private:
  std::vector<torch::Tensor> params_;
  std::vector<torch::Tensor> m_, v_;
  double lr_;
  OptimizerMode mode_;
  double beta1_;
  int64_t t_ = 0;
  static constexpr double kBeta2 = 0.999, kEps = 1e-8;
};

}  // namespace mg
