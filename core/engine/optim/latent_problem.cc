#include "core/engine/optim/latent_problem.h"

#include <torch/torch.h>

#include "core/engine/svbrdf_maps.h"

namespace mg {

LatentProblem::LatentProblem(const stylegan2::Generator& generator,
                             const FlashRenderer& renderer,
                             const ImageLoss& loss,
                             const std::vector<LatentStart>& starts,
                             const torch::Tensor& light_power,
                             bool optimize_light,
                             const ValidationViews* validation)
    : generator_(generator),
      renderer_(renderer),
      loss_(loss),
      validation_(validation) {
  std::vector<torch::Tensor> ws;
  for (const auto& s : starts) {
    names_.push_back(s.name);
    ws.push_back(s.wplus);
  }
  wplus_ = torch::cat(ws, 0).detach().clone().set_requires_grad(true);
  for (size_t i = 0; i < starts[0].noise.size(); ++i) {
    std::vector<torch::Tensor> layer;
    for (const auto& s : starts) layer.push_back(s.noise[i]);
    noise_.push_back(
        torch::cat(layer, 0).detach().clone().set_requires_grad(true));
  }
  problem_.groups.push_back({"wplus", {wplus_}, {Phase::kWPlus}});
  problem_.groups.push_back({"noise", noise_, {Phase::kNoise}});
  if (optimize_light) {
    std::vector<torch::Tensor> lights;
    for (const auto& s : starts)
      lights.push_back((s.light_power.defined() ? s.light_power : light_power)
                           .to(light_power.options())
                           .view({1, 3}));
    light_ = torch::cat(lights, 0).detach().clone();
    light_.set_requires_grad(true);
    problem_.groups.push_back(
        {"light", {light_}, {Phase::kWPlus, Phase::kNoise}});
  }
  problem_.alternates = true;
  problem_.maps = [this] { return Maps(); };
  problem_.evaluate = [this](Phase phase) {
    const torch::Tensor maps = Maps(phase);
    LossTerms terms = loss_(renderer_.RenderLinear(maps, light_), phase);
    if (validation_)
      terms.validation = validation_->Score(
          maps, light_.defined() ? light_.detach() : torch::Tensor());
    return terms;
  };
}

torch::Tensor LatentProblem::Maps(Phase phase) const {
  // The group a phase does not step is held constant, so backward skips its
  // gradients (the styles' reductions in the noise phase).
  const bool w_grad = phase != Phase::kNoise,
             noise_grad = phase != Phase::kWPlus;
  std::vector<torch::Tensor> noise = noise_;
  if (!noise_grad) {
    for (auto& n : noise) n = n.detach();
  }
  return ClampEncodedMaps(
      generator_.Synthesis(w_grad ? wplus_ : wplus_.detach(), noise),
      RoughnessClamp::kLatent);
}

LatentStart LatentProblem::Extract(int64_t b) const {
  LatentStart s;
  s.name = names_[b];
  s.wplus = wplus_.detach().narrow(0, b, 1).clone();
  for (const auto& n : noise_)
    s.noise.push_back(n.detach().narrow(0, b, 1).clone());
  if (light_.defined()) s.light_power = LightPower(b);
  return s;
}

torch::Tensor LatentProblem::LightPower(int64_t b) const {
  if (!light_.defined()) return renderer_.light_power();
  return light_.detach()[b].clone();
}

std::string LatentProblem::start_names() const {
  std::string s;
  for (const auto& n : names_) s += (s.empty() ? "" : "+") + n;
  return s;
}

}  // namespace mg
