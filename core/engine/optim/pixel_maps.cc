#include "core/engine/optim/pixel_maps.h"

#include <torch/torch.h>

#include "core/engine/device.h"

namespace mg {

namespace {
using torch::indexing::Slice;
constexpr double kMaxTilt = 0.85;  // |normal.xy| bound, about 58 degrees
constexpr double kRange = 0.999;   // keeps atanh finite at the ends
constexpr double kRadiusEps = 1e-12;
constexpr double kRoughnessRange = 0.8;  // linear roughness in [0.006, 0.87]

// Per-channel range of the tanh channels (dif 3, rgh 1, spe 3): [1,7,1,1].
torch::Tensor TanhScale(const torch::TensorOptions& opts) {
  return torch::tensor({1.0, 1.0, 1.0, kRoughnessRange, 1.0, 1.0, 1.0}, opts)
      .view({1, 7, 1, 1});
}

torch::Tensor Channels(const torch::Tensor& t, int64_t a, int64_t b) {
  return t.index({Slice(), Slice(a, b)});
}
}  // namespace

PixelMaps::PixelMaps(const torch::Tensor& encoded, PixelParam param)
    : param_(param) {
  torch::NoGradGuard no_grad;
  auto e = encoded.clamp(-1, 1);
  if (param == PixelParam::kDirect) {
    variable_ = e.clone();
  } else {
    // Inverse of Encoded(): atanh per channel, radial atanh for normals.
    auto rest = torch::cat({Channels(e, 0, 3), Channels(e, 5, 9)}, 1);
    auto scale_c = TanhScale(e.options());
    auto u_rest = torch::atanh((rest / scale_c).clamp(-kRange, kRange));
    auto xy = Channels(e, 3, 5);
    auto r = xy.norm(2, 1, true).clamp_max(kMaxTilt * kRange);
    auto scale = torch::atanh(r / kMaxTilt) / (r + kRadiusEps);
    auto u_xy = torch::where(r > 1e-6, xy * scale, xy / kMaxTilt);
    variable_ =
        torch::cat({Channels(u_rest, 0, 3), u_xy, Channels(u_rest, 3, 7)}, 1);
  }
  variable_.set_requires_grad(true);
}

torch::Tensor PixelMaps::Encoded() const {
  if (param_ == PixelParam::kDirect) return variable_.clamp(-1, 1);
  auto u = variable_;
  auto uxy = Channels(u, 3, 5);
  auto s = (uxy.pow(2).sum(1, true) + kRadiusEps).sqrt();
  auto xy = uxy * (kMaxTilt * torch::tanh(s) / s);
  auto rest =
      torch::tanh(torch::cat({Channels(u, 0, 3), Channels(u, 5, 9)}, 1)) *
      TanhScale(u.options());
  return torch::cat({Channels(rest, 0, 3), xy, Channels(rest, 3, 7)}, 1);
}

torch::Tensor PixelMaps::RandomInit(int64_t res, torch::TensorOptions opts) {
  auto n = [&](int64_t c) { return HostRandn({1, c, res, res}, opts); };
  auto to_enc = [](const torch::Tensor& v) { return v.clamp(0, 1) * 2 - 1; };
  auto dif = to_enc(n(3) / 8 + 0.5);
  auto nxy = (n(2) / 4).clamp(-1, 1);
  auto rgh = to_enc(n(1) / 16 + 0.2);
  auto spe = to_enc(n(3) / 32 + 0.04);
  return torch::cat({dif, nxy, rgh, spe}, 1);
}

torch::Tensor PixelMaps::ConstInit(int64_t res, torch::TensorOptions opts) {
  auto full = [&](int64_t c, double v) {
    return torch::full({1, c, res, res}, v, opts);
  };
  return torch::cat({full(3, 0.5 * 2 - 1), full(2, 0.0), full(1, 0.2 * 2 - 1),
                     full(3, 0.04 * 2 - 1)},
                    1);
}

torch::Tensor PixelMaps::BroadConstInit(int64_t res,
                                        torch::TensorOptions opts) {
  auto maps = ConstInit(res, opts);
  maps.narrow(1, 5, 1).fill_(0.5 * 2 - 1);
  maps.narrow(1, 6, 3).fill_(0.1 * 2 - 1);
  return maps;
}

}  // namespace mg
