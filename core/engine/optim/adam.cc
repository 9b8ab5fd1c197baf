#include "core/engine/optim/adam.h"

#include <torch/torch.h>

#include <cmath>

namespace mg {

AdamGroup::AdamGroup(std::vector<torch::Tensor> params, double lr,
                     OptimizerMode mode, double beta1)
    : params_(std::move(params)), lr_(lr), mode_(mode), beta1_(beta1) {
  for (const auto& p : params_) {
    m_.push_back(torch::zeros_like(p));
    v_.push_back(torch::zeros_like(p));
  }
}

void AdamGroup::Step(double clip, double lr_scale) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> grads;
  for (const auto& p : params_) {
    grads.push_back(p.grad().defined() ? p.grad().clone()
                                       : torch::zeros_like(p));
  }
  if (clip > 0 && !grads.empty()) {
    // Per batch row (one start each) so two starts never share a scale.
    const int64_t batch = grads[0].size(0);
    auto sq = torch::zeros({batch}, grads[0].options());
    for (const auto& g : grads) sq += g.pow(2).reshape({batch, -1}).sum(1);
    auto scale = (clip / (sq.sqrt() + 1e-12)).clamp_max(1.0);
    for (auto& g : grads) {
      std::vector<int64_t> shape(g.dim(), 1);
      shape[0] = batch;
      g.mul_(scale.view(shape));
    }
  }
  ++t_;
  const double lr = lr_ * lr_scale;
  for (size_t i = 0; i < params_.size(); ++i) {
    auto& g = grads[i];
    if (mode_ == OptimizerMode::kPublicFreshAdam) {
      params_[i].sub_(lr * g / (g.abs() + kEps));
      continue;
    }
    m_[i].mul_(beta1_).add_(g, 1 - beta1_);
    v_[i].mul_(kBeta2).addcmul_(g, g, 1 - kBeta2);
    const double bc1 = 1 - std::pow(beta1_, static_cast<double>(t_));
    const double bc2 = 1 - std::pow(kBeta2, static_cast<double>(t_));
    auto denom = (v_[i] / bc2).sqrt().add_(kEps);
    params_[i].sub_(lr / bc1 * m_[i] / denom);
  }
}

std::vector<torch::Tensor> AdamGroup::State() const {
  std::vector<torch::Tensor> s;
  for (size_t i = 0; i < m_.size(); ++i) {
    s.push_back(m_[i].clone());
    s.push_back(v_[i].clone());
  }
  // The step count stays on the host: restoring it never waits on a GPU.
  s.push_back(torch::tensor(static_cast<double>(t_),
                            torch::TensorOptions(torch::kFloat64)));
  return s;
}

void AdamGroup::SetState(const std::vector<torch::Tensor>& state) {
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < m_.size(); ++i) {
    m_[i].copy_(state[2 * i]);
    v_[i].copy_(state[2 * i + 1]);
  }
  t_ = static_cast<int64_t>(state.back().item<double>());
}

}  // namespace mg
