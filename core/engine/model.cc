// Model directory convention (every file but the generator is optional):
//   materialgan.pth          generator state dict            role "generator"
//   latent_avg_W+_256.pt     mean W+ [1,L,w]                 role "latent_avg"
//   latent_const_W+_256.pt   specular start W+ [1,L,w]       "latent_const_w"
//   latent_const_N_256.pt    its noise maps, list of L-1 "latent_const_noise"
//   vgg19-dcbb9e9d.pth or vgg19.pth  torchvision VGG-19      "vgg19"
//   vgg_conv.pt              old-pipeline VGG-19             "vgg_conv"
// The torchvision weights (new pipeline, docs/model-format.md §5.1) win
// when both VGG files exist.
// A `.pth` path instead of a directory loads the generator alone.
#include "core/engine/model.h"

#include <sys/stat.h>
#include <torch/torch.h>

#include "core/engine/sha256.h"
#include "core/engine/stylegan2/state_dict_layout.h"
#include "core/engine/torch_file/torch_file.h"

namespace mg {
namespace {

bool IsDirectory(const std::string& path) {
  struct stat st {};
  return stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

bool IsFile(const std::string& path) {
  struct stat st {};
  return stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

StatusOr<ManifestEntry> Describe(const std::string& role,
                                 const std::string& path) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) return NotFoundError(path + ": not found");
  ManifestEntry e;
  e.role = role;
  e.path = path;
  e.bytes = static_cast<int64_t>(st.st_size);
  MG_ASSIGN_OR_RETURN(e.sha256, Sha256File(path));
  return e;
}

StatusOr<torch::Tensor> LoadLatent(const std::string& path,
                                   const stylegan2::Architecture& arch) {
  MG_ASSIGN_OR_RETURN(torch::Tensor t, torch_file::LoadTensor(path));
  const std::vector<int64_t> expected = {1, arch.num_ws, arch.w_dim};
  if (t.sizes().vec() != expected || !t.is_floating_point()) {
    return InvalidArgumentError(path + ": W+ latent has shape " +
                                stylegan2::ShapeString(t.sizes().vec()) +
                                ", the generator expects " +
                                stylegan2::ShapeString(expected));
  }
  return t.to(torch::kFloat32).clone();
}

StatusOr<ManifestEntry> AddVgg(const std::string& path, VggConvention conv,
                               Model& model) {
  MG_ASSIGN_OR_RETURN(auto state, torch_file::LoadStateDict(path));
  auto vgg = Vgg19Features::FromStateDict(state, conv);
  if (!vgg.ok()) return vgg.status().WithContext(path);
  model.vgg = *vgg;
  return Describe(conv == VggConvention::kTorchvision ? "vgg19" : "vgg_conv",
                  path);
}

StatusOr<Model> LoadModelOrThrow(const std::string& path) {
  Model model;
  std::string dir;
  std::string generator_path = path;
  if (IsDirectory(path)) {
    dir = path;
    generator_path = dir + "/materialgan.pth";
    if (!IsFile(generator_path)) {
      return NotFoundError("model directory " + dir +
                           " has no materialgan.pth");
    }
  } else if (!IsFile(path)) {
    return NotFoundError(path + ": no such model directory or file");
  }
  MG_ASSIGN_OR_RETURN(auto state, torch_file::LoadStateDict(generator_path));
  auto generator = stylegan2::Generator::FromStateDict(state);
  if (!generator.ok()) return generator.status().WithContext(generator_path);
  model.generator = *generator;
  MG_ASSIGN_OR_RETURN(ManifestEntry g, Describe("generator", generator_path));
  model.generator_sha256 = g.sha256;
  model.manifest.push_back(g);
  if (dir.empty()) return model;

  const auto& arch = model.generator->architecture();
  const std::string avg = dir + "/latent_avg_W+_256.pt";
  if (IsFile(avg)) {
    MG_ASSIGN_OR_RETURN(model.latent_avg, LoadLatent(avg, arch));
    MG_ASSIGN_OR_RETURN(ManifestEntry e, Describe("latent_avg", avg));
    model.manifest.push_back(e);
  }
  const std::string cw = dir + "/latent_const_W+_256.pt";
  if (IsFile(cw)) {
    MG_ASSIGN_OR_RETURN(model.latent_const_w, LoadLatent(cw, arch));
    MG_ASSIGN_OR_RETURN(ManifestEntry e, Describe("latent_const_w", cw));
    model.manifest.push_back(e);
  }
  const std::string cn = dir + "/latent_const_N_256.pt";
  if (IsFile(cn)) {
    MG_ASSIGN_OR_RETURN(model.latent_const_noise, LoadNoiseList(cn, arch));
    MG_ASSIGN_OR_RETURN(ManifestEntry e, Describe("latent_const_noise", cn));
    model.manifest.push_back(e);
  }
  for (const char* name : {"vgg19-dcbb9e9d.pth", "vgg19.pth"}) {
    const std::string p = dir + "/" + name;
    if (!model.vgg && IsFile(p)) {
      MG_ASSIGN_OR_RETURN(ManifestEntry e,
                          AddVgg(p, VggConvention::kTorchvision, model));
      model.manifest.push_back(e);
    }
  }
  const std::string old_vgg = dir + "/vgg_conv.pt";
  if (IsFile(old_vgg)) {
    if (model.vgg) {
      MG_ASSIGN_OR_RETURN(ManifestEntry e,
                          Describe("vgg_conv (unused)", old_vgg));
      model.manifest.push_back(e);
    } else {
      MG_ASSIGN_OR_RETURN(ManifestEntry e,
                          AddVgg(old_vgg, VggConvention::kVggConv, model));
      model.manifest.push_back(e);
    }
  }
  return model;
}

}  // namespace

StatusOr<std::vector<torch::Tensor>> LoadNoiseList(
    const std::string& path, const stylegan2::Architecture& arch) {
  MG_ASSIGN_OR_RETURN(auto list, torch_file::LoadTensorList(path));
  const auto& res = arch.noise_resolutions;
  if (list.size() != res.size()) {
    return InvalidArgumentError(path + ": " + std::to_string(list.size()) +
                                " noise maps, the generator has " +
                                std::to_string(res.size()) + " noisy layers");
  }
  std::vector<torch::Tensor> out;
  for (size_t i = 0; i < list.size(); ++i) {
    const int64_t r = res[i];
    const auto& n = list[i];
    // [1,1,r,r] as saved; [r,r] and [1,r,r] hold the same map.
    const bool ok = n.is_floating_point() && n.numel() == r * r &&
                    n.dim() >= 2 && n.size(-1) == r && n.size(-2) == r;
    if (!ok) {
      return InvalidArgumentError(
          path + ": noise map " + std::to_string(i) + " has shape " +
          stylegan2::ShapeString(n.sizes().vec()) + ", expected [1, 1, " +
          std::to_string(r) + ", " + std::to_string(r) + "]");
    }
    out.push_back(n.reshape({1, 1, r, r}).to(torch::kFloat32).clone());
  }
  return out;
}

StatusOr<torch::Tensor> LoadLatentFile(const std::string& path,
                                       const stylegan2::Architecture& arch) {
  try {
    return LoadLatent(path, arch);
  } catch (const c10::Error& e) {
    return InternalError(path + ": " + e.what_without_backtrace());
  }
}

torch::Tensor Model::MeanLatent() const {
  return latent_avg.defined() ? latent_avg : generator->MeanLatent();
}

torch::Device Model::device() const {
  return generator ? generator->options().device() : torch::Device(torch::kCPU);
}

Model Model::On(torch::Device to) const {
  if (device() == to) return *this;
  torch::NoGradGuard no_grad;
  Model m = *this;
  if (generator) m.generator = generator->CopyTo(to);
  if (vgg) m.vgg = vgg->CopyTo(to);
  if (latent_avg.defined()) m.latent_avg = latent_avg.to(to);
  if (latent_const_w.defined()) m.latent_const_w = latent_const_w.to(to);
  for (auto& n : m.latent_const_noise) n = n.to(to);
  return m;
}

StatusOr<Model> LoadModel(const std::string& path) {
  try {
    return LoadModelOrThrow(path);
  } catch (const c10::Error& e) {
    return InternalError(path + ": " + e.what_without_backtrace());
  } catch (const std::exception& e) {
    return InternalError(path + ": " + e.what());
  }
}

}  // namespace mg
