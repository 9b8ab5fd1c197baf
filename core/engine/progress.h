// What the engine reports while it works, and how callers stop it.
#pragma once

#include <atomic>
#include <map>
#include <string>

namespace mg {

// kStep: one optimiser step. kStage: a stage begins or a note (no step).
// kWarning: something went wrong and was handled (`message` says what).
// kDone: the job finished; `summary_json` holds the summary.
enum class ProgressKind { kStep, kStage, kWarning, kDone };

struct ProgressEvent {
  ProgressKind kind = ProgressKind::kStep;
  std::string stage;  // stage:: names (core/engine/optim/modes.h)
  std::string start;  // initialisation: "mean", "specular", "random", ...
  std::string phase;  // "wplus", "noise", "joint", "pixels"
  int resolution = 0;
  int iteration = 0;                     // 1-based within the stage
  int budget = 0;                        // iterations planned for the stage
  std::map<std::string, double> losses;  // "mse", "vgg", "total", ...
  double step_seconds = 0;
  double eta_seconds = 0;    // whole job, remaining
  std::string message;       // notes and warnings, empty for plain steps
  std::string summary_json;  // kDone only
};

class ProgressSink {
 public:
  virtual ~ProgressSink() = default;
  virtual void OnProgress(const ProgressEvent& event) = 0;
};

// Cooperative cancellation, checked by the engine before every step.
class CancelToken {
 public:
  void Cancel() { cancelled_.store(true); }
  bool cancelled() const { return cancelled_.load(); }

 private:
  std::atomic<bool> cancelled_{false};
};

}  // namespace mg
