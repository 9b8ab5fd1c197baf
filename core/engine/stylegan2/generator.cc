#include "core/engine/stylegan2/generator.h"

#include <torch/torch.h>

#include <cmath>

#include "core/engine/stylegan2/ops.h"
#include "core/engine/stylegan2/state_dict_layout.h"

namespace mg::stylegan2 {
namespace {

constexpr double kMappingLrMul = 0.01;
constexpr double kPixelNormEps = 1e-8;

enum class UpForm { kNone, kPhases, kTransposed };

// One modulated layer with its weights in the layout the ops want.
struct ModulatedLayer {
  torch::Tensor style_weight;    // [Cin, w_dim]
  torch::Tensor style_bias;      // [Cin]
  torch::Tensor weight;          // OIHW, up-conv phases or transposed
  torch::Tensor weight_sq;       // [Cout, Cin], demodulated layers only
  torch::Tensor bias;            // [Cout]
  torch::Tensor noise_strength;  // 0-d, conv layers only
  torch::Tensor kernel;          // [1,1,4,4], transposed up-convs only
  UpForm up = UpForm::kNone;

  std::vector<torch::Tensor*> tensors() {
    return {&style_weight, &style_bias, &weight,        &weight_sq,
            &bias,         &kernel,     &noise_strength};
  }
};

// Which form of the up-conv is faster, measured on a 2-core AVX-512 CPU
// (docs/benchmarks.md): the phase form at few channels or tiny images,
// transposed conv + blur where Cin >= 512 and the output is 32^2 or more
// (128^2: 0.12 s against 0.25 s forward and backward).
UpForm FasterUpForm(int64_t cin, int64_t out_resolution) {
  return cin >= 512 && out_resolution >= 32 ? UpForm::kTransposed
                                            : UpForm::kPhases;
}

torch::Tensor Get(const StateDict& state, const std::string& key) {
  return state.at(key).to(torch::kFloat32).contiguous();
}

ModulatedLayer MakeLayer(const StateDict& state, const std::string& name,
                         UpForm up, bool torgb) {
  ModulatedLayer l;
  l.style_weight = Get(state, name + ".style.fc.weight");
  l.style_bias = Get(state, name + ".style.bias");
  torch::Tensor hwio = Get(state, name + ".weight");  // [kh,kw,Cin,Cout]
  const double fan_in = double(hwio.size(0) * hwio.size(1) * hwio.size(2));
  hwio = hwio * (1.0 / std::sqrt(fan_in));
  l.bias = Get(state, name + ".bias");
  if (torgb) {
    l.weight = hwio.permute({3, 2, 0, 1}).contiguous();
    return l;
  }
  // [Cout,Cin]: sum over taps of the gained weight squared.
  l.weight_sq = hwio.square().sum(std::vector<int64_t>{0, 1}).t().contiguous();
  l.up = up;
  if (up == UpForm::kNone) {
    l.weight = hwio.permute({3, 2, 0, 1}).contiguous();
  } else if (up == UpForm::kPhases) {
    l.weight = UpConvPhaseWeights(hwio, Get(state, name + ".filter.kernel"));
  } else {
    l.weight = UpConvTransposedWeights(hwio);
    l.kernel = Get(state, name + ".filter.kernel");
  }
  l.noise_strength = Get(state, name + ".noise_strength");
  return l;
}

}  // namespace

struct Generator::Impl {
  Architecture arch;
  std::vector<torch::Tensor> mapping_weight;  // [out, in]
  std::vector<torch::Tensor> mapping_bias;    // [out]
  torch::Tensor w_avg;                        // [w_dim]
  torch::Tensor constant;                     // [1, C0, 4, 4]
  std::vector<ModulatedLayer> layers;         // layer0 .. layer{2n-2}
  std::vector<ModulatedLayer> outputs;        // output0 .. output{n-1}
  torch::Tensor skip_kernel;                  // [1,1,4,4]

  std::vector<torch::Tensor*> tensors() {
    std::vector<torch::Tensor*> all = {&w_avg, &constant, &skip_kernel};
    for (auto& t : mapping_weight) all.push_back(&t);
    for (auto& t : mapping_bias) all.push_back(&t);
    for (auto* group : {&layers, &outputs}) {
      for (auto& l : *group) {
        for (torch::Tensor* t : l.tensors()) {
          if (t->defined()) all.push_back(t);
        }
      }
    }
    return all;
  }
};

Generator::Generator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Generator::~Generator() = default;

StatusOr<std::shared_ptr<Generator>> Generator::FromStateDict(
    const StateDict& state) {
  try {
    MG_ASSIGN_OR_RETURN(Architecture arch, InferArchitecture(state));
    MG_RETURN_IF_ERROR(ValidateStateDict(state, arch));
    torch::NoGradGuard no_grad;
    auto impl = std::make_unique<Impl>();
    impl->arch = arch;
    for (int i = 0; i < arch.mapping_layers; ++i) {
      const std::string name = "mapping.dense" + std::to_string(i);
      impl->mapping_weight.push_back(Get(state, name + ".fc.weight"));
      impl->mapping_bias.push_back(Get(state, name + ".bias"));
    }
    impl->w_avg = Get(state, "truncation.w_avg");
    impl->constant = Get(state, "synthesis.early_layer.const");
    const int blocks = static_cast<int>(arch.block_channels.size());
    for (int i = 0; i < 2 * blocks - 1; ++i) {
      // Odd layers open block (i + 1) / 2 by up-sampling into it.
      const int b = (i + 1) / 2;
      const UpForm up =
          i % 2 == 1 ? FasterUpForm(arch.block_channels[b - 1], int64_t{4} << b)
                     : UpForm::kNone;
      impl->layers.push_back(
          MakeLayer(state, "synthesis.layer" + std::to_string(i), up, false));
    }
    for (int b = 0; b < blocks; ++b) {
      impl->outputs.push_back(MakeLayer(
          state, "synthesis.output" + std::to_string(b), UpForm::kNone, true));
    }
    impl->skip_kernel = Get(state, "synthesis.upsample.kernel");
    return std::shared_ptr<Generator>(new Generator(std::move(impl)));
  } catch (const c10::Error& e) {
    return InternalError(std::string("building the generator: ") +
                         e.what_without_backtrace());
  }
}

const Architecture& Generator::architecture() const { return impl_->arch; }

torch::Tensor Generator::Mapping(const torch::Tensor& z) const {
  TORCH_CHECK(z.dim() == 2 && z.size(1) == impl_->arch.z_dim,
              "Mapping: z must be [B, ", impl_->arch.z_dim, "], got ",
              z.sizes());
  torch::Tensor x =
      z * torch::rsqrt(z.square().mean(1, /*keepdim=*/true) + kPixelNormEps);
  for (size_t i = 0; i < impl_->mapping_weight.size(); ++i) {
    const torch::Tensor& w = impl_->mapping_weight[i];
    const double gain = kMappingLrMul / std::sqrt(double(w.size(1)));
    x = LeakyReluGain(torch::addmm(impl_->mapping_bias[i] * kMappingLrMul, x,
                                   w.t(), /*beta=*/1.0, /*alpha=*/gain));
  }
  return x;  // [B, w_dim]
}

torch::Tensor Generator::BroadcastAndTruncate(const torch::Tensor& w) const {
  TORCH_CHECK(w.dim() == 2 && w.size(1) == impl_->arch.w_dim,
              "BroadcastAndTruncate: w must be [B, ", impl_->arch.w_dim,
              "], got ", w.sizes());
  // [B, L, w_dim]; psi = 1 over all rows, computed as the public code does.
  torch::Tensor wplus = w.unsqueeze(1).repeat({1, impl_->arch.num_ws, 1});
  return impl_->w_avg + (wplus - impl_->w_avg) * 1.0;
}

Status Generator::ValidateInputs(
    const torch::Tensor& wplus,
    const std::vector<torch::Tensor>& noises) const {
  const Architecture& a = impl_->arch;
  if (!wplus.defined() || wplus.dim() != 3 || wplus.size(1) != a.num_ws ||
      wplus.size(2) != a.w_dim) {
    return InvalidArgumentError(
        "W+ must be [B, " + std::to_string(a.num_ws) + ", " +
        std::to_string(a.w_dim) + "], got " +
        (wplus.defined() ? ShapeString(wplus.sizes().vec()) : "nothing"));
  }
  if (noises.size() != a.noise_resolutions.size()) {
    return InvalidArgumentError(std::to_string(a.noise_resolutions.size()) +
                                " noise maps expected, got " +
                                std::to_string(noises.size()));
  }
  const int64_t batch = wplus.size(0);
  for (size_t i = 0; i < noises.size(); ++i) {
    const int64_t r = a.noise_resolutions[i];
    const auto& n = noises[i];
    if (!n.defined() || n.dim() != 4 ||
        (n.size(0) != 1 && n.size(0) != batch) || n.size(1) != 1 ||
        n.size(2) != r || n.size(3) != r) {
      return InvalidArgumentError(
          "noise map " + std::to_string(i) + " must be [1 or " +
          std::to_string(batch) + ", 1, " + std::to_string(r) + ", " +
          std::to_string(r) + "], got " +
          (n.defined() ? ShapeString(n.sizes().vec()) : "nothing"));
    }
  }
  return OkStatus();
}

torch::Tensor Generator::Synthesis(
    const torch::Tensor& wplus,
    const std::vector<torch::Tensor>& noises) const {
  const Status valid = ValidateInputs(wplus, noises);
  TORCH_CHECK(valid.ok(), "Synthesis: ", valid.message());
  const int64_t batch = wplus.size(0);
  auto row = [&](int i) { return wplus.select(1, i); };  // [B, w_dim]
  auto conv = [&](int i, const torch::Tensor& x) {
    const ModulatedLayer& l = impl_->layers[i];
    const torch::Tensor s = Styles(row(i), l.style_weight, l.style_bias);
    torch::Tensor y = l.up == UpForm::kPhases
                          ? ModulatedUpConv3x3(x, s, l.weight, l.weight_sq)
                      : l.up == UpForm::kTransposed
                          ? ModulatedUpConvTransposed3x3(x, s, l.weight,
                                                         l.kernel, l.weight_sq)
                          : ModulatedConv3x3(x, s, l.weight, l.weight_sq);
    return NoiseBiasActivation(y, noises[i], l.noise_strength, l.bias);
  };
  auto torgb = [&](int k, const torch::Tensor& x) {
    const ModulatedLayer& l = impl_->outputs[k];
    const torch::Tensor s =
        Styles(row(2 * k + 1), l.style_weight, l.style_bias);
    return ModulatedToRgb(x, s, l.weight, l.bias);
  };
  torch::Tensor x = impl_->constant.expand({batch, -1, -1, -1});
  x = conv(0, x);
  torch::Tensor img = torgb(0, x);
  for (int b = 1; b < static_cast<int>(impl_->outputs.size()); ++b) {
    x = conv(2 * b, conv(2 * b - 1, x));
    img = torgb(b, x) + UpsampleSkip(img, impl_->skip_kernel);
  }
  return img;  // [B, C, res, res]
}

torch::Tensor Generator::MeanLatent() const {
  return impl_->w_avg.view({1, 1, -1}).repeat({1, impl_->arch.num_ws, 1});
}

std::vector<torch::Tensor> Generator::ZeroNoise(int64_t batch) const {
  std::vector<torch::Tensor> out;
  for (int r : impl_->arch.noise_resolutions) {
    out.push_back(torch::zeros({batch, 1, r, r}, options()));
  }
  return out;
}

void Generator::To(torch::TensorOptions options) {
  torch::NoGradGuard no_grad;
  for (torch::Tensor* t : impl_->tensors()) *t = t->to(options);
}

std::shared_ptr<Generator> Generator::CopyTo(torch::Device device) const {
  std::shared_ptr<Generator> copy(
      new Generator(std::make_unique<Impl>(*impl_)));
  copy->To(options().device(device));
  return copy;
}

torch::TensorOptions Generator::options() const {
  return impl_->constant.options();
}

std::vector<torch::Tensor> Generator::Weights() const {
  std::vector<torch::Tensor> out;
  for (torch::Tensor* t : impl_->tensors()) out.push_back(*t);
  return out;
}

}  // namespace mg::stylegan2
