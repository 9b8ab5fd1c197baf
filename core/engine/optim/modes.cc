#include "core/engine/optim/modes.h"

namespace mg {

const std::vector<InitModeInfo>& InitModes() {
  static const std::vector<InitModeInfo> kModes = {
      {InitMode::kAdaptive, "adaptive",
       "80-step trials of mean and specular, the lower loss continues (mean "
       "only without highlights)"},
      {InitMode::kPaper, "paper", "mean and specular both to the end"},
      {InitMode::kPublic, "public",
       "public code: 80-step trials, winner by last MSE, rerun from scratch"},
      {InitMode::kMean, "mean", "the mean latent, zero noise"},
      {InitMode::kSpecular, "specular",
       "the latent_const start (derived when the files are absent)"},
      {InitMode::kRandom, "random", "random latent and noise / random maps"},
      {InitMode::kConst, "const",
       "materialgan: the latent_const start; perpixel: constant maps"},
  };
  return kModes;
}

const char* InitModeName(InitMode mode) {
  return InitModes()[static_cast<size_t>(mode)].name;
}

std::optional<InitMode> ParseInitMode(const std::string& name) {
  for (const auto& m : InitModes())
    if (name == m.name) return m.mode;
  return std::nullopt;
}

const char* MethodName(Method method) {
  return method == Method::kPerPixel ? "perpixel" : "materialgan";
}

const char* OptimizerName(OptimizerMode mode) {
  return mode == OptimizerMode::kAdam ? "adam" : "public";
}

const char* ScheduleName(PhaseSchedule schedule) {
  switch (schedule) {
    case PhaseSchedule::kSequential:
      return "sequential";
    case PhaseSchedule::kJoint:
      return "joint";
    case PhaseSchedule::kAlternate:
      break;
  }
  return "alternate";
}

const char* LrDecayName(LrDecay decay) {
  return decay == LrDecay::kCosine ? "cosine" : "constant";
}

}  // namespace mg
