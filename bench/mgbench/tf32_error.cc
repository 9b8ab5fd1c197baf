#include "bench/mgbench/tf32_error.h"

#include <ATen/Context.h>
#include <torch/torch.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <vector>

#include "bench/mgbench/scenes.h"
#include "core/engine/flash_renderer.h"
#include "core/engine/json_writer.h"
#include "core/engine/svbrdf_maps.h"

namespace mg::bench {
namespace {

struct Difference {
  double max_abs = 0;
  double rms = 0;
};

Difference Compare(const torch::Tensor& got, const torch::Tensor& reference) {
  const torch::Tensor d = got.to(torch::kCPU, torch::kFloat64) -
                          reference.to(torch::kCPU, torch::kFloat64);
  return {d.abs().max().item<double>(),
          d.square().mean().sqrt().item<double>()};
}

std::string ToJson(const Difference& d) {
  return JsonObject().Add("max_abs", d.max_abs).Add("rms", d.rms).str();
}

void SetTf32(bool on) {
  at::globalContext().setAllowTF32CuBLAS(on);
  at::globalContext().setAllowTF32CuDNN(on);
}

// The reference: maps of a latent of `model` on the CPU, rendered in float64.
struct Reference {
  torch::Tensor wplus;
  std::vector<torch::Tensor> noise;
  torch::Tensor maps;     // [1,9,R,R] float32, clamped as the fit clamps
  torch::Tensor renders;  // [1,N,3,R,R] float64
  std::vector<torch::Tensor> features;  // VGG of the renders, float32
};

Reference MakeReference(const Model& model, const Lighting& lighting,
                        uint64_t seed) {
  torch::manual_seed(seed);
  const auto& g = *model.generator;
  Reference r;
  r.wplus = g.BroadcastAndTruncate(
      g.Mapping(torch::randn({1, g.architecture().z_dim}, g.options())));
  for (auto& n : g.ZeroNoise(1)) r.noise.push_back(torch::randn_like(n));
  r.maps =
      ClampEncodedMaps(g.Synthesis(r.wplus, r.noise), RoughnessClamp::kLatent);
  const FlashRenderer renderer(lighting, r.maps.size(-1), torch::kFloat64);
  r.renders = renderer.Render(r.maps.to(torch::kFloat64));
  r.features = model.vgg->Extract(r.renders[0].to(torch::kFloat32));
  return r;
}

std::vector<torch::Tensor> On(const std::vector<torch::Tensor>& ts,
                              torch::Device device) {
  std::vector<torch::Tensor> out;
  for (const auto& t : ts) out.push_back(t.to(device));
  return out;
}

// Seconds per generator + VGG forward pass on `model`'s device.
double PassSeconds(const Model& model, const torch::Tensor& wplus,
                   const std::vector<torch::Tensor>& noise,
                   const torch::Tensor& renders, int passes) {
  double sink = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < passes; ++i) {
    sink += model.generator->Synthesis(wplus, noise).sum().item<double>();
    sink += model.vgg->Extract(renders).back().sum().item<double>();
  }
  const std::chrono::duration<double> took =
      std::chrono::steady_clock::now() - start;
  return sink == sink ? took.count() / passes : -1;  // NaN: not a timing
}

}  // namespace

Status RunTf32Error(const Tf32Settings& s, const std::string& out_dir) {
  std::filesystem::create_directories(out_dir);
  RandomModelSpec spec = s.generator;
  spec.vgg = true;
  std::string note;
  MG_ASSIGN_OR_RETURN(const Model host,
                      LoadOrRandomModel(s.model_dir, spec, &note));
  if (!host.vgg) {
    return InvalidArgumentError("--tf32-error needs VGG-19 weights in " +
                                s.model_dir);
  }
  torch::NoGradGuard no_grad;
  const Lighting lighting = SpiralLights(s.views);
  const Reference ref = MakeReference(host, lighting, s.seed);
  const Model model = host.On(s.device);
  const auto opts = torch::TensorOptions().device(s.device);
  const FlashRenderer renderer(lighting, ref.maps.size(-1), opts);
  const torch::Tensor wplus = ref.wplus.to(s.device);
  const std::vector<torch::Tensor> noise = On(ref.noise, s.device);
  const torch::Tensor ref_renders =
      ref.renders[0].to(opts.dtype(torch::kFloat32));

  std::string settings;
  bool allowed = true;
  for (bool tf32 : {false, true}) {
    SetTf32(tf32);
    const torch::Tensor maps = ClampEncodedMaps(
        model.generator->Synthesis(wplus, noise), RoughnessClamp::kLatent);
    const Difference map_error = Compare(maps, ref.maps);
    // The renderer alone (float32 here, float64 in the reference) and the
    // whole path from the latent.
    const Difference render_error =
        Compare(renderer.Render(ref.maps.to(opts)), ref.renders);
    const Difference path_error = Compare(renderer.Render(maps), ref.renders);
    const std::vector<torch::Tensor> features = model.vgg->Extract(ref_renders);
    std::string vgg;
    for (size_t k = 0; k < features.size(); ++k) {
      const double scale = ref.features[k].abs().max().item<double>();
      const Difference d = Compare(features[k], ref.features[k]);
      vgg += (k ? "," : "") + JsonObject()
                                  .Add("layer", static_cast<int>(k))
                                  .Add("max_abs_relative", d.max_abs / scale)
                                  .Add("rms_relative", d.rms / scale)
                                  .str();
    }
    if (tf32) {
      allowed = map_error.max_abs <= kTf32Tolerance &&
                path_error.max_abs <= kTf32Tolerance;
    }
    const double seconds =
        PassSeconds(model, wplus, noise, ref_renders, s.timed_passes);
    settings += std::string(tf32 ? "," : "") +
                JsonObject()
                    .Add("tf32", tf32)
                    .Raw("generator_maps", ToJson(map_error))
                    .Raw("renderer_float32", ToJson(render_error))
                    .Raw("latent_to_render", ToJson(path_error))
                    .Raw("vgg", "[" + vgg + "]")
                    .Add("forward_pass_seconds", seconds)
                    .str();
  }
  SetTf32(false);  // the engine's default (core/engine/device.h)
  JsonObject out;
  out.Add("model", note)
      .Add("device", s.device.str())
      .Add("resolution", static_cast<int64_t>(ref.maps.size(-1)))
      .Add("views", s.views)
      .Add("tolerance", kTf32Tolerance)
      .Add("tf32_within_tolerance", allowed)
      .Raw("settings", "[" + settings + "]");
  const std::string file = out_dir + "/tf32_error.json";
  std::ofstream f(file);
  f << out.str();
  if (!f) return InternalError("cannot write " + file);
  return OkStatus();
}

}  // namespace mg::bench
