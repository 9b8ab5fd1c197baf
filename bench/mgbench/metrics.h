// Image and map errors used by every benchmark mode.
#pragma once

#include <torch/types.h>

#include <map>
#include <string>

namespace mg::bench {

// Root mean square of a - b over every element.
double Rmse(const torch::Tensor& a, const torch::Tensor& b);

// Mean SSIM of images [N,3,H,W] in [0,1]: 11x11 Gaussian window, sigma 1.5,
// C1 = 0.01^2, C2 = 0.03^2, valid region only, averaged over channels.
double Ssim(const torch::Tensor& a, const torch::Tensor& b);

// Per-map RMSE of encoded maps [1,9,R,R] against the truth (resampled to
// the maps' side when they differ): keys diffuse, normal, roughness,
// specular, all.
std::map<std::string, double> MapRmse(const torch::Tensor& maps,
                                      const torch::Tensor& truth);

// True when every element is finite.
bool AllFinite(const torch::Tensor& t);

}  // namespace mg::bench
