#include "core/engine/optim/image_loss.h"

#include <torch/torch.h>

#include "core/engine/flash_renderer.h"

namespace mg {

torch::Tensor GammaEncodeLeaky(const torch::Tensor& linear, double leak) {
  auto encoded = GammaEncode(linear);
  if (leak <= 0) return encoded;
  auto clamped = linear.clamp(1e-6, 1);
  // Value unchanged; gradient `leak` where the clamp cut it off.
  return encoded + leak * (linear - clamped - (linear - clamped).detach());
}

ImageLoss::ImageLoss(torch::Tensor targets, std::shared_ptr<Vgg19Features> vgg,
                     ImageLossOptions options)
    : targets_(std::move(targets)),
      vgg_(std::move(vgg)),
      options_(std::move(options)) {
  if (!uses_vgg()) return;
  torch::NoGradGuard no_grad;
  target_features_ = vgg_->Extract(targets_);
  for (const auto& f : target_features_) feature_count_ += f[0].numel();
}

LossTerms ImageLoss::operator()(const torch::Tensor& renders_linear,
                                Phase phase) const {
  const int64_t batch = renders_linear.size(0);
  auto renders = GammaEncodeLeaky(renders_linear, options_.black_leak);
  auto diff = renders - targets_.unsqueeze(0);  // [B,N,3,R,R]
  LossTerms t;
  t.mse = diff.pow(2).reshape({batch, -1}).mean(1);  // [B]
  const auto& w =
      phase == Phase::kNoise ? options_.weights_noise : options_.weights_wplus;
  // Layers past the last weighted one (all of VGG when every weight of the
  // phase is 0) are not evaluated.
  int depth = 0;
  for (size_t j = 0; j < w.size(); ++j)
    if (w[j] != 0) depth = static_cast<int>(j) + 1;
  if (!uses_vgg() || depth == 0) {
    t.vgg = torch::zeros_like(t.mse);
    t.total = t.mse;
    return t;
  }
  int64_t views = targets_.size(0);
  torch::Tensor picked;  // [k] view indices, undefined = all
  if (options_.vgg_views > 0 && options_.vgg_views < views) {
    // Drawn on the host: the same views on every device. A GPU gets them
    // by an asynchronous copy from pinned memory, which waits for nothing.
    picked = torch::randperm(views, torch::TensorOptions(torch::kLong))
                 .narrow(0, 0, options_.vgg_views);
    if (renders.is_cuda())
      picked = picked.pin_memory().to(renders.device(), /*non_blocking=*/true);
    renders = renders.index_select(1, picked);
    views = options_.vgg_views;
  }
  auto features = vgg_->Extract(
      renders.reshape({batch * views, 3, renders.size(-2), renders.size(-1)}),
      depth);
  auto sum = torch::zeros({batch}, t.mse.options());
  for (size_t j = 0; j < features.size(); ++j) {
    const auto target = picked.defined()
                            ? target_features_[j].index_select(0, picked)
                            : target_features_[j];
    const auto f = features[j].view({batch, views, -1});
    const auto g = target.view({1, views, -1}).expand_as(f);
    // mse_loss's backward is one fused pass; (f - g).pow(2) took three, and
    // splitting f per start zero-fills a full-size gradient per start.
    sum = sum +
          w[j] * w[j] * torch::mse_loss(f, g, at::Reduction::None).sum({1, 2});
  }
  t.vgg = sum / static_cast<double>(views * feature_count_);
  t.total = t.mse + options_.vgg_weight * t.vgg;
  return t;
}

}  // namespace mg
