#include "core/engine/stylegan2/state_dict_layout.h"

#include <torch/torch.h>

#include <algorithm>
#include <map>

namespace mg::stylegan2 {
namespace {

std::string LayerName(int i) { return "synthesis.layer" + std::to_string(i); }
std::string OutputName(int b) { return "synthesis.output" + std::to_string(b); }

bool HasPrefix(const StateDict& state, const std::string& prefix) {
  auto it = state.lower_bound(prefix);
  return it != state.end() && it->first.compare(0, prefix.size(), prefix) == 0;
}

// Consecutive indices i = 0, 1, ... with some key "<stem><i>.".
int CountIndexed(const StateDict& state, const std::string& stem) {
  int n = 0;
  while (HasPrefix(state, stem + std::to_string(n) + ".")) ++n;
  return n;
}

// Majority vote over (key, dim) sources; sources that are absent or too
// short are skipped. Ties go to the earliest source.
class Vote {
 public:
  explicit Vote(const StateDict& state) : state_(state) {}
  void Add(const std::string& key, int64_t dim) {
    auto it = state_.find(key);
    if (it == state_.end()) return;
    const auto& t = it->second;
    const int64_t d = dim < 0 ? t.dim() + dim : dim;
    if (d < 0 || d >= t.dim()) return;
    const int64_t v = t.size(d);
    if (!counts_.count(v)) order_.push_back(v);
    ++counts_[v];
  }
  StatusOr<int> Result(const std::string& what) const {
    if (order_.empty()) {
      return InvalidArgumentError("generator state dict: cannot infer " + what +
                                  " (none of the tensors carrying it exist)");
    }
    int64_t best = order_.front();
    for (int64_t v : order_) {
      if (counts_.at(v) > counts_.at(best)) best = v;
    }
    return static_cast<int>(best);
  }

 private:
  const StateDict& state_;
  std::map<int64_t, int> counts_;
  std::vector<int64_t> order_;
};

void AddStyleVotes(Vote& vote, const std::string& name) {
  vote.Add(name + ".style.fc.weight", 1);
}

}  // namespace

std::string ShapeString(const std::vector<int64_t>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) {
    s += (i ? ", " : "") + std::to_string(shape[i]);
  }
  return s + "]";
}

StatusOr<Architecture> InferArchitecture(const StateDict& state) {
  Architecture arch;
  arch.mapping_layers = CountIndexed(state, "mapping.dense");
  const int num_outputs = CountIndexed(state, "synthesis.output");
  const int num_layers = CountIndexed(state, "synthesis.layer");
  const int blocks = std::max(num_outputs, (num_layers + 1) / 2);
  if (blocks == 0 || arch.mapping_layers == 0) {
    return InvalidArgumentError(
        "not a StyleGAN2 generator state dict: no mapping.dense0.* or "
        "synthesis.layer0.* / synthesis.output0.* keys");
  }
  arch.resolution = 4 << (blocks - 1);
  arch.num_ws = 2 * blocks;

  // The mapping runs z -> hidden -> ... -> hidden -> w: dense0 reads z,
  // the last dense writes w, every inner width is the hidden one. w is also
  // the width of w_avg and the input of every style affine.
  const int last = arch.mapping_layers - 1;
  auto dense = [](int i) { return "mapping.dense" + std::to_string(i); };
  Vote w_dim(state);
  w_dim.Add("truncation.w_avg", 0);
  w_dim.Add(dense(last) + ".fc.weight", 0);
  w_dim.Add(dense(last) + ".bias", 0);
  for (int i = 0; i < 2 * blocks - 1; ++i) AddStyleVotes(w_dim, LayerName(i));
  for (int b = 0; b < blocks; ++b) AddStyleVotes(w_dim, OutputName(b));
  MG_ASSIGN_OR_RETURN(arch.w_dim, w_dim.Result("w_dim"));

  Vote z_dim(state);
  z_dim.Add(dense(0) + ".fc.weight", 1);
  auto z = z_dim.Result("z_dim");
  arch.z_dim = z.ok() ? *z : arch.w_dim;

  if (last == 0) {
    arch.mapping_width = arch.w_dim;  // no hidden layer
  } else {
    Vote hidden(state);
    for (int i = 0; i < last; ++i) {
      hidden.Add(dense(i) + ".fc.weight", 0);
      hidden.Add(dense(i) + ".bias", 0);
      hidden.Add(dense(i + 1) + ".fc.weight", 1);
    }
    MG_ASSIGN_OR_RETURN(arch.mapping_width, hidden.Result("mapping width"));
  }

  Vote image_channels(state);
  for (int b = 0; b < blocks; ++b) {
    image_channels.Add(OutputName(b) + ".bias", 0);
    image_channels.Add(OutputName(b) + ".weight", 3);
  }
  MG_ASSIGN_OR_RETURN(arch.image_channels,
                      image_channels.Result("image channels"));

  // Channels of block b: outputs of layer{2b-1} and layer{2b}, inputs of
  // layer{2b}, output{b} and layer{2b+1}.
  for (int b = 0; b < blocks; ++b) {
    Vote ch(state);
    const std::string c = LayerName(2 * b);
    ch.Add(c + ".weight", 3);
    ch.Add(c + ".weight", 2);
    ch.Add(c + ".bias", 0);
    ch.Add(c + ".style.fc.weight", 0);
    ch.Add(c + ".style.bias", 0);
    if (b == 0) {
      ch.Add("synthesis.early_layer.const", 1);
    } else {
      const std::string u = LayerName(2 * b - 1);
      ch.Add(u + ".weight", 3);
      ch.Add(u + ".bias", 0);
    }
    const std::string o = OutputName(b);
    ch.Add(o + ".weight", 2);
    ch.Add(o + ".style.fc.weight", 0);
    ch.Add(o + ".style.bias", 0);
    if (b + 1 < blocks) {
      const std::string next = LayerName(2 * b + 1);
      ch.Add(next + ".weight", 2);
      ch.Add(next + ".style.fc.weight", 0);
      ch.Add(next + ".style.bias", 0);
    }
    MG_ASSIGN_OR_RETURN(int channels,
                        ch.Result("channels of block " + std::to_string(b)));
    arch.block_channels.push_back(channels);
  }
  arch.noise_resolutions.push_back(4);
  for (int b = 1; b < blocks; ++b) {
    arch.noise_resolutions.push_back(4 << b);
    arch.noise_resolutions.push_back(4 << b);
  }
  for (const auto& spec : ExpectedLayout(arch)) {
    if (!spec.parameter) continue;
    int64_t n = 1;
    for (int64_t d : spec.shape) n *= d;
    arch.parameter_count += n;
  }
  return arch;
}

std::vector<KeySpec> ExpectedLayout(const Architecture& a) {
  std::vector<KeySpec> specs;
  const int64_t w = a.w_dim;
  const int64_t rgb = a.image_channels;
  for (int i = 0; i < a.mapping_layers; ++i) {
    const std::string name = "mapping.dense" + std::to_string(i);
    const int64_t in = i == 0 ? a.z_dim : a.mapping_width;
    const int64_t out = i + 1 == a.mapping_layers ? w : a.mapping_width;
    specs.push_back({name + ".fc.weight", {out, in}, true});
    specs.push_back({name + ".bias", {out}, true});
  }
  specs.push_back({"truncation.w_avg", {w}, false});
  auto style = [&](const std::string& name, int64_t cin) {
    specs.push_back({name + ".style.fc.weight", {cin, w}, true});
    specs.push_back({name + ".style.bias", {cin}, true});
  };
  auto conv = [&](int i, int64_t cin, int64_t cout, int64_t res, bool up) {
    const std::string name = LayerName(i);
    specs.push_back({name + ".weight", {3, 3, cin, cout}, true});
    specs.push_back({name + ".bias", {cout}, true});
    specs.push_back({name + ".noise_strength", {}, true});
    specs.push_back({name + ".noise", {1, 1, res, res}, false});
    if (up) specs.push_back({name + ".filter.kernel", {1, 1, 4, 4}, false});
    style(name, cin);
  };
  auto torgb = [&](int b, int64_t cin) {
    const std::string name = OutputName(b);
    specs.push_back({name + ".weight", {1, 1, cin, rgb}, true});
    specs.push_back({name + ".bias", {rgb}, true});
    style(name, cin);
  };
  const auto& ch = a.block_channels;
  specs.push_back({"synthesis.early_layer.const", {1, ch[0], 4, 4}, true});
  conv(0, ch[0], ch[0], 4, false);
  torgb(0, ch[0]);
  for (size_t b = 1; b < ch.size(); ++b) {
    const int64_t res = int64_t(4) << b;
    conv(2 * b - 1, ch[b - 1], ch[b], res, true);
    conv(2 * b, ch[b], ch[b], res, false);
    torgb(b, ch[b]);
  }
  specs.push_back({"synthesis.upsample.kernel", {1, 1, 4, 4}, false});
  return specs;
}

Status ValidateStateDict(const StateDict& state, const Architecture& arch) {
  std::vector<std::string> problems;
  std::map<std::string, bool> expected;
  for (const auto& spec : ExpectedLayout(arch)) {
    expected[spec.name] = true;
    auto it = state.find(spec.name);
    if (it == state.end()) {
      problems.push_back("missing key '" + spec.name + "' (expected shape " +
                         ShapeString(spec.shape) + ")");
      continue;
    }
    const torch::Tensor& t = it->second;
    const std::vector<int64_t> actual = t.sizes().vec();
    if (actual != spec.shape) {
      problems.push_back("key '" + spec.name + "' has shape " +
                         ShapeString(actual) + ", expected " +
                         ShapeString(spec.shape));
    } else if (!t.is_floating_point()) {
      problems.push_back("key '" + spec.name + "' has dtype " +
                         std::string(c10::toString(t.scalar_type())) +
                         ", expected floating point");
    } else if (!torch::isfinite(t).all().item<bool>()) {
      problems.push_back("key '" + spec.name + "' contains NaN or Inf");
    }
  }
  for (const auto& [name, t] : state) {
    // The converter deletes truncation.truncation; a file may still have it.
    if (expected.count(name) || name == "truncation.truncation") continue;
    problems.push_back("unexpected key '" + name + "' (shape " +
                       ShapeString(t.sizes().vec()) + ")");
  }
  if (problems.empty()) return OkStatus();
  std::string msg = "generator state dict does not match the inferred " +
                    std::to_string(arch.resolution) + "x" +
                    std::to_string(arch.resolution) + " architecture: ";
  constexpr size_t kShown = 8;
  for (size_t i = 0; i < std::min(problems.size(), kShown); ++i) {
    msg += (i ? "; " : "") + problems[i];
  }
  if (problems.size() > kShown) {
    msg += "; and " + std::to_string(problems.size() - kShown) + " more";
  }
  return InvalidArgumentError(msg);
}

}  // namespace mg::stylegan2
