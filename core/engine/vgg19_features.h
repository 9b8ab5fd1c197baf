// VGG-19 feature stack of the perceptual loss: ReLU outputs after conv1_1,
// conv1_2, conv3_2 and conv4_2, evaluated no deeper than conv4_2.
#pragma once

#include <torch/types.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/engine/status.h"

namespace mg {

enum class VggConvention {
  kTorchvision,  // features.N.*, average pooling, mean/std with 0.255 quirk
  kVggConv,      // old vgg_conv.pt convX_Y.*, max pooling, Caffe-mean input
};

class Vgg19Features {
 public:
  static StatusOr<std::shared_ptr<Vgg19Features>> FromStateDict(
      const std::map<std::string, torch::Tensor>& state,
      VggConvention convention);

  // He-initialised weights in `convention`'s key layout, zero biases: the
  // tests' and benchmarks' stand-in for the ImageNet weights.
  static std::map<std::string, torch::Tensor> RandomStateDict(
      uint64_t seed, VggConvention convention);

  // x: [N,3,H,W] RGB in [0,1] (gamma-encoded renders or photos).
  // Returns the first `depth` (1..4) feature maps, input normalisation
  // included; the layers past the last one asked for are not evaluated.
  std::vector<torch::Tensor> Extract(const torch::Tensor& x,
                                     int depth = 4) const;

  VggConvention convention() const;
  void To(torch::TensorOptions options);
  // A copy with its weights on `device`; this one is left as it is.
  std::shared_ptr<Vgg19Features> CopyTo(torch::Device device) const;
  ~Vgg19Features();

 private:
  struct Impl;
  explicit Vgg19Features(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace mg
