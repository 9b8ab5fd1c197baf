// The optimisation loop shared by the latent and per-pixel methods: phase
// schedule, Adam per variable group, a guarded step (non-finite rollback and
// step halving), the step's record (history, progress, snapshots), the stop
// test (fit_stop.h) and checkpoints (fit_checkpoint.h).
#pragma once

#include <torch/types.h>

#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "core/engine/optim/adam.h"
#include "core/engine/optim/modes.h"
#include "core/engine/optim/work_ledger.h"
#include "core/engine/progress.h"
#include "core/engine/status.h"

namespace mg {

// One optimiser step of one start, as the history keeps it.
struct LossRecord {
  std::string stage, start, phase;
  int resolution = 0, iteration = 0;
  double mse = 0, vgg = 0, total = 0, seconds = 0;
};

enum class Phase { kWPlus, kNoise, kJoint, kPixels };
const char* PhaseName(Phase phase);
// Which phase iteration `i` (0-based) of `total` runs.
Phase PhaseAt(PhaseSchedule schedule, int phase_steps, int i, int total);

// Per-start losses of a batch of B independent starts, each [B].
struct LossTerms {
  torch::Tensor mse, vgg, total;
  // Error on views that are scored, not fitted (validation_views.h), of the
  // same variables; undefined when the problem has none.
  torch::Tensor validation;
};

struct VariableGroup {
  std::string name;                    // "wplus", "noise", "pixels", "light"
  std::vector<torch::Tensor> tensors;  // leaves, batch-major [B,...]
  std::vector<Phase> phases;           // phases it is optimised in
};

struct FitProblem {
  std::vector<VariableGroup> groups;
  std::function<LossTerms(Phase)> evaluate;  // builds the graph
  Phase single_phase = Phase::kJoint;        // used when no W+/noise split
  bool alternates = false;              // latent problems follow the schedule
  std::function<torch::Tensor()> maps;  // [B,9,R,R] current, for snapshots
  WorkKind work = WorkKind::kLatent;    // which ETA rate its steps time
};

struct FitSettings {
  std::string stage, start;
  int resolution = 0;
  int iterations = 100;  // fixed count, or the max when adaptive
  bool adaptive = false;
  int min_iterations = 0;
  double rel_tolerance = 1e-3;
  int window = 50;
  // Stop on the problem's validation score (ValidationStop, fit_stop.h)
  // instead of the training loss's stall, and end at its best iterate:
  // rel_tolerance is then the gain that counts and `window` the least
  // patience in steps.
  bool stop_on_validation = false;
  double patience = 0.25;  // x the steps up to the last gain
  // Times the validated fit goes back to its best iterate at half the rate
  // when its score stalls, before it stops.
  int plateau_halvings = 0;
  int halving_patience = 0;          // the least patience after a halving
  bool last_after_halvings = false;  // ends at the last iterate, not the best
  double deadline_s = 0;             // absolute job clock seconds; 0 = none
  double lr = 0.02;
  LrDecay lr_decay = LrDecay::kConstant;
  double lr_final = 1;        // cosine: lr's fraction at the last step
  int warmup_steps = 0;       // linear ramp up to lr over these steps
  double noise_lr_scale = 1;  // the noise group's rate relative to lr
  OptimizerMode optimizer = OptimizerMode::kAdam;
  double adam_beta1 = kTorchAdamBeta1;  // persistent Adam's momentum decay
  PhaseSchedule schedule = PhaseSchedule::kAlternate;
  int phase_steps = 10;
  double grad_clip = 0;
  int max_nonfinite_retries = 8;
  std::string checkpoint_path;  // empty = none
  int checkpoint_every = 50;
  // Steps whose losses and finiteness are read back to the host at once. 1
  // reads each step before the next (the CPU's default: nothing to wait
  // for); more keeps a GPU queued, at the price of stopping up to this many
  // steps late and of rolling a non-finite step back to the last read.
  int read_every = 1;
};

// The factor on the rate at iteration `i` (0-based) of the settings' planned
// steps: warm-up ramp times decay.
double LrFactor(const FitSettings& settings, int i);

// Job-wide state the loop reports into.
struct FitContext {
  ProgressSink* progress = nullptr;
  CancelToken* cancel = nullptr;
  std::vector<LossRecord>* history = nullptr;
  std::chrono::steady_clock::time_point job_start;
  WorkLedger work;  // the ETA's planned and done work (work_ledger.h)
  int working_resolution = 0;
  int done_steps = 0;
  int nonfinite_events = 0;
  // Test hook: poisons the loss at these global step numbers.
  std::vector<int> inject_nan_at;
  // ReconstructOptions::snapshot and its period in done_steps.
  std::function<void(const torch::Tensor&, int, const std::string&)> snapshot;
  int snapshot_every = 0;
  double Elapsed() const;
};

struct FitOutcome {
  std::vector<double> mse, vgg, total;  // per start, at the final variables
  int iterations = 0;                   // steps taken
  // The step whose variables the fit returns (stop_on_validation: the best
  // by the validation score); 0 = the last.
  int best_iteration = 0;
};

StatusOr<FitOutcome> RunFit(FitProblem& problem, const FitSettings& settings,
                            FitContext& ctx);

// Loss terms at the current variables without building a graph.
FitOutcome EvaluateNow(FitProblem& problem, Phase phase);

}  // namespace mg
