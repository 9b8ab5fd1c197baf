#include "core/engine/optim/fit_checkpoint.h"

#include <torch/torch.h>

#include <filesystem>

namespace mg {

std::vector<torch::Tensor> SnapshotVariables(const FitProblem& p) {
  std::vector<torch::Tensor> s;
  for (const auto& g : p.groups)
    for (const auto& t : g.tensors) s.push_back(t.detach().clone());
  return s;
}

void RestoreVariables(FitProblem& p, const std::vector<torch::Tensor>& s) {
  torch::NoGradGuard no_grad;
  size_t k = 0;
  for (auto& g : p.groups)
    for (auto& t : g.tensors) t.copy_(s[k++]);
}

// Layout: [iteration, lr] then every variable, then each group's Adam.
Status SaveFitCheckpoint(const std::string& path, int iteration,
                         const FitProblem& p,
                         const std::vector<AdamGroup>& adams) {
  std::vector<torch::Tensor> all = {
      torch::tensor({static_cast<double>(iteration), adams[0].lr()},
                    torch::TensorOptions(torch::kFloat64))};
  // On the host: a job resumes on whichever device runs it next.
  for (auto& t : SnapshotVariables(p)) all.push_back(t.cpu());
  for (const auto& a : adams)
    for (auto& t : a.State()) all.push_back(t.cpu());
  const std::string tmp = path + ".tmp";
  try {
    torch::save(all, tmp);
  } catch (const c10::Error& e) {
    return InternalError("cannot write checkpoint " + tmp);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);  // atomic: never a torn file
  if (ec) return InternalError("cannot move checkpoint to " + path);
  return OkStatus();
}

int LoadFitCheckpoint(const std::string& path, FitProblem& p,
                      std::vector<AdamGroup>& adams) {
  if (path.empty() || !std::filesystem::exists(path)) return 0;
  std::vector<torch::Tensor> all;
  try {
    torch::load(all, path);
  } catch (const c10::Error&) {
    return 0;  // unreadable: start over rather than fail the job
  }
  size_t n_vars = 0, n_adam = 0;
  for (const auto& g : p.groups) n_vars += g.tensors.size();
  for (const auto& a : adams) n_adam += 2 * a.params().size() + 1;
  if (all.size() != 1 + n_vars + n_adam) return 0;
  std::vector<torch::Tensor> vars(all.begin() + 1, all.begin() + 1 + n_vars);
  size_t k = 0;
  for (const auto& g : p.groups)
    for (const auto& t : g.tensors)
      if (!vars[k++].sizes().equals(t.sizes())) return 0;
  RestoreVariables(p, vars);
  size_t off = 1 + n_vars;
  for (auto& a : adams) {
    const size_t len = 2 * a.params().size() + 1;
    a.SetState({all.begin() + off, all.begin() + off + len});
    a.set_lr(all[0][1].item<double>());
    off += len;
  }
  return static_cast<int>(all[0][0].item<double>());
}

namespace {
// Refinement checkpoints are named main_path + kRefineSuffix + resolution.
constexpr char kRefineSuffix[] = ".refine";
}  // namespace

std::string RefineCheckpointPath(const std::string& main_path, int resolution) {
  return main_path + kRefineSuffix + std::to_string(resolution);
}

void RemoveFitCheckpoints(const std::string& main_path) {
  namespace fs = std::filesystem;
  const fs::path main(main_path);
  const std::string prefix = main.filename().string() + kRefineSuffix;
  std::error_code ec;
  fs::remove(main, ec);
  for (const auto& entry : fs::directory_iterator(main.parent_path(), ec)) {
    if (entry.path().filename().string().rfind(prefix, 0) == 0)
      fs::remove(entry.path(), ec);
  }
}

}  // namespace mg
