// What the engine reports while it works, and how callers stop it.
#pragma once

#include <atomic>
#include <map>
#include <string>

namespace mg {

struct ProgressEvent {
  std::string stage;  // "optimise", "trial", "refine", ...
  std::string start;  // initialisation: "mean", "specular", "random", ...
  std::string phase;  // "wplus", "noise", "joint", "pixels"
  int resolution = 0;
  int iteration = 0;  // 1-based within the stage
  int budget = 0;     // iterations planned for the stage
  std::map<std::string, double> losses;  // "mse", "vgg", "total", ...
  double step_seconds = 0;
  double eta_seconds = 0;   // whole job, remaining
  std::string message;      // warnings and notes, empty for plain steps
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
