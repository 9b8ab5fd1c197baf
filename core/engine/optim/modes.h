// The choices the optimiser and the planner share (method, start selection,
// optimiser, phase schedule) and the one table of their names and of the
// stage names progress events carry.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace mg {

enum class Method { kMaterialGan, kPerPixel };
// Start selection: adaptive (project default), paper (both to the end),
// public (80-iteration trials, winner from scratch), or one fixed start.
// const is the public "const" start: the latent_const files (an embedded
// constant glossy material) for materialgan, constant maps per-pixel.
enum class InitMode {
  kAdaptive,
  kPaper,
  kPublic,
  kMean,
  kSpecular,
  kRandom,
  kConst
};
enum class OptimizerMode { kAdam, kPublicFreshAdam };
// torch.optim.Adam's default first-moment (momentum) decay, the public
// code's; the project default's is in defaults.h.
inline constexpr double kTorchAdamBeta1 = 0.9;
enum class PhaseSchedule { kAlternate, kSequential, kJoint };
// Step size over a fit's planned steps: constant, or a half cosine from the
// rate down to a fraction of it at the last planned step.
enum class LrDecay { kConstant, kCosine };

struct InitModeInfo {
  InitMode mode;
  const char* name;         // command line, summaries, logs
  const char* description;  // mgrecon --help
};
// Every init mode once, in enum order.
const std::vector<InitModeInfo>& InitModes();
const char* InitModeName(InitMode mode);
std::optional<InitMode> ParseInitMode(const std::string& name);

const char* MethodName(Method method);          // "materialgan", "perpixel"
const char* OptimizerName(OptimizerMode mode);  // "adam", "public"
const char* ScheduleName(PhaseSchedule schedule);
const char* LrDecayName(LrDecay decay);  // "constant", "cosine"

// Stage names of progress events, the history and the summary. The server
// adds its own (decode, register, write) around the engine's.
namespace stage {
inline constexpr char kDecode[] = "decode";
inline constexpr char kRegister[] = "register";
inline constexpr char kPrepare[] = "prepare";
inline constexpr char kTrial[] = "trial";
inline constexpr char kOptimise[] = "optimise";
inline constexpr char kPolish[] = "polish";
inline constexpr char kRefine[] = "refine";
inline constexpr char kWrite[] = "write";
inline constexpr char kDone[] = "done";
}  // namespace stage

}  // namespace mg
