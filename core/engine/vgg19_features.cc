#include "core/engine/vgg19_features.h"

#include <torch/torch.h>

#include <cmath>

#include "core/engine/stylegan2/state_dict_layout.h"

namespace mg {
namespace {

struct ConvSpec {
  const char* old_name;   // vgg_conv.pt
  int torchvision_index;  // features.N
  int64_t cin, cout;
  bool feature;     // its ReLU output is one of the four features
  bool pool_after;  // a 2x2 pooling follows
};

// VGG-19 up to conv4_2, the deepest layer the loss uses.
constexpr ConvSpec kConvs[] = {
    {"conv1_1", 0, 3, 64, true, false},
    {"conv1_2", 2, 64, 64, true, true},
    {"conv2_1", 5, 64, 128, false, false},
    {"conv2_2", 7, 128, 128, false, true},
    {"conv3_1", 10, 128, 256, false, false},
    {"conv3_2", 12, 256, 256, true, false},
    {"conv3_3", 14, 256, 256, false, false},
    {"conv3_4", 16, 256, 256, false, true},
    {"conv4_1", 19, 256, 512, false, false},
    {"conv4_2", 21, 512, 512, true, false},
};

std::string KeyStem(const ConvSpec& c, VggConvention convention) {
  return convention == VggConvention::kTorchvision
             ? "features." + std::to_string(c.torchvision_index)
             : std::string(c.old_name);
}

StatusOr<torch::Tensor> Take(const std::map<std::string, torch::Tensor>& state,
                             const std::string& key,
                             const std::vector<int64_t>& shape) {
  auto it = state.find(key);
  if (it == state.end()) {
    return InvalidArgumentError("VGG-19 state dict: missing key '" + key +
                                "' (expected shape " +
                                stylegan2::ShapeString(shape) + ")");
  }
  if (it->second.sizes().vec() != shape || !it->second.is_floating_point()) {
    return InvalidArgumentError(
        "VGG-19 state dict: key '" + key + "' has shape " +
        stylegan2::ShapeString(it->second.sizes().vec()) + ", expected " +
        stylegan2::ShapeString(shape));
  }
  return it->second.to(torch::kFloat32).contiguous();
}

}  // namespace

struct Vgg19Features::Impl {
  VggConvention convention;
  std::vector<torch::Tensor> weights;  // [Cout,Cin,3,3]
  std::vector<torch::Tensor> biases;   // [Cout]
  torch::Tensor mean;                  // [1,3,1,1]
  torch::Tensor scale;                 // [1,3,1,1], multiplies (x - mean)
};

Vgg19Features::Vgg19Features(std::unique_ptr<Impl> impl)
    : impl_(std::move(impl)) {}
Vgg19Features::~Vgg19Features() = default;

std::map<std::string, torch::Tensor> Vgg19Features::RandomStateDict(
    uint64_t seed, VggConvention convention) {
  torch::manual_seed(seed);
  // On the host, as loaded state dicts are; CopyTo moves the weights.
  const auto host_opts = torch::TensorOptions(torch::kFloat32);
  std::map<std::string, torch::Tensor> state;
  for (const auto& c : kConvs) {
    const std::string stem = KeyStem(c, convention);
    state[stem + ".weight"] = torch::randn({c.cout, c.cin, 3, 3}, host_opts) *
                              std::sqrt(2.0 / (9.0 * c.cin));
    state[stem + ".bias"] = torch::zeros({c.cout}, host_opts);
  }
  return state;
}

StatusOr<std::shared_ptr<Vgg19Features>> Vgg19Features::FromStateDict(
    const std::map<std::string, torch::Tensor>& state,
    VggConvention convention) {
  try {
    torch::NoGradGuard no_grad;
    auto impl = std::make_unique<Impl>();
    impl->convention = convention;
    for (const ConvSpec& c : kConvs) {
      const std::string stem = KeyStem(c, convention);
      MG_ASSIGN_OR_RETURN(torch::Tensor w,
                          Take(state, stem + ".weight", {c.cout, c.cin, 3, 3}));
      MG_ASSIGN_OR_RETURN(torch::Tensor b,
                          Take(state, stem + ".bias", {c.cout}));
      impl->weights.push_back(w);
      impl->biases.push_back(b);
    }
    // Beside the weights (where the state dict was loaded).
    const auto opts = impl->weights[0].options();
    if (convention == VggConvention::kTorchvision) {
      // The public std has 0.255 for blue (a typo kept for parity).
      impl->mean = torch::tensor({0.485f, 0.456f, 0.406f}, opts);
      impl->scale = 1.0 / torch::tensor({0.229f, 0.224f, 0.255f}, opts);
    } else {
      // Caffe means / 255 in R, G, B order, no channel swap.
      impl->mean = torch::tensor({0.48501961f, 0.45795686f, 0.40760392f}, opts);
      impl->scale = torch::full({3}, 255.0f, opts);
    }
    impl->mean = impl->mean.view({1, 3, 1, 1});
    impl->scale = impl->scale.view({1, 3, 1, 1});
    return std::shared_ptr<Vgg19Features>(new Vgg19Features(std::move(impl)));
  } catch (const c10::Error& e) {
    return InternalError(std::string("building VGG-19: ") +
                         e.what_without_backtrace());
  }
}

std::vector<torch::Tensor> Vgg19Features::Extract(const torch::Tensor& x,
                                                  int depth) const {
  TORCH_CHECK(x.dim() == 4 && x.size(1) == 3,
              "Vgg19Features: input must be [N,3,H,W], got ", x.sizes());
  const bool avg = impl_->convention == VggConvention::kTorchvision;
  torch::Tensor h = (x - impl_->mean) * impl_->scale;
  std::vector<torch::Tensor> features;
  for (size_t i = 0; i < std::size(kConvs); ++i) {
    h = torch::relu(torch::conv2d(h, impl_->weights[i], impl_->biases[i],
                                  /*stride=*/1, /*padding=*/1));
    if (kConvs[i].feature) {
      features.push_back(h);
      if (static_cast<int>(features.size()) >= depth) break;
    }
    if (kConvs[i].pool_after) {
      h = avg ? torch::avg_pool2d(h, 2) : torch::max_pool2d(h, 2);
    }
  }
  return features;  // relu1_1, relu1_2, relu3_2, relu4_2
}

VggConvention Vgg19Features::convention() const { return impl_->convention; }

void Vgg19Features::To(torch::TensorOptions options) {
  torch::NoGradGuard no_grad;
  for (auto& t : impl_->weights) t = t.to(options);
  for (auto& t : impl_->biases) t = t.to(options);
  impl_->mean = impl_->mean.to(options);
  impl_->scale = impl_->scale.to(options);
}

std::shared_ptr<Vgg19Features> Vgg19Features::CopyTo(
    torch::Device device) const {
  std::shared_ptr<Vgg19Features> copy(
      new Vgg19Features(std::make_unique<Impl>(*impl_)));
  copy->To(impl_->mean.options().device(device));
  return copy;
}

}  // namespace mg
