#include "core/engine/optim/fit_loop.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/engine/device.h"
#include "core/engine/optim/fit_checkpoint.h"
#include "core/engine/optim/fit_record.h"
#include "core/engine/optim/fit_stop.h"

namespace mg {

namespace {

using Clock = std::chrono::steady_clock;
// A checkpoint at least this often as well as every `checkpoint_every`
// steps: slow steps (refinement at 1024^2) would otherwise leave a server
// killed now and then without progress to resume, and quarantined
// (server/jobs/quarantine.h).
constexpr double kMaxSecondsBetweenCheckpoints = 5;
constexpr char kNoiseGroup[] = "noise";  // latent_problem.cc's group name

std::vector<std::string> SplitStarts(const std::string& starts, int64_t n) {
  std::vector<std::string> out;
  std::stringstream ss(starts);
  std::string item;
  while (std::getline(ss, item, '+')) out.push_back(item);
  while (static_cast<int64_t>(out.size()) < n) out.push_back(starts);
  out.resize(n);
  return out;
}

bool Active(const VariableGroup& g, Phase phase) {
  if (phase == Phase::kJoint) return true;
  return std::find(g.phases.begin(), g.phases.end(), phase) != g.phases.end();
}

// 1 when the loss and the gradients of the groups `phase` steps are
// finite, else 0: a device flag [1], read back with the step's losses.
torch::Tensor FiniteFlag(const torch::Tensor& loss, const FitProblem& p,
                         Phase phase) {
  auto ok = torch::isfinite(loss).all();
  for (const auto& g : p.groups)
    if (Active(g, phase))
      for (const auto& t : g.tensors)
        if (t.grad().defined())
          ok = ok.logical_and(torch::isfinite(t.grad()).all());
  return ok.to(torch::kFloat64).view({1});
}

// The state a non-finite step rolls back to: the variables and Adam
// moments before the last step whose loss and gradients were read finite.
struct GoodState {
  std::vector<torch::Tensor> variables;
  std::vector<std::vector<torch::Tensor>> adams;

  void Save(const FitProblem& p, const std::vector<AdamGroup>& a) {
    variables = SnapshotVariables(p);
    adams.clear();
    for (const auto& g : a) adams.push_back(g.State());
  }
};

// A step taken whose losses and finiteness are still on the device.
struct PendingStep {
  Phase phase = Phase::kJoint;
  int index = 0;  // 0-based iteration
  LossTerms terms;
  torch::Tensor finite;  // FiniteFlag
  double seconds = 0;
  std::vector<torch::Tensor> before;  // the variables `terms` were taken at,
                                      // kept when stopping on validation
};

// One RunFit: steps are taken at once and read back every
// settings.read_every steps (fit_loop.h), with the non-finite rollback,
// records, checkpoints and the stop test applied at each read.
class FitRun {
 public:
  FitRun(FitProblem& problem, const FitSettings& settings, FitContext& ctx)
      : p_(problem),
        s_(settings),
        ctx_(ctx),
        stall_(settings.window, settings.rel_tolerance),
        validation_(settings.rel_tolerance, settings.patience,
                    settings.window) {
    for (const auto& g : p_.groups)
      adams_.emplace_back(g.tensors, s_.lr, s_.optimizer, s_.adam_beta1);
    start_names_ = SplitStarts(s_.start, p_.groups[0].tensors[0].size(0));
  }

  StatusOr<FitOutcome> Run();

 private:
  enum class Verdict { kGo, kRetry, kStop };

  bool PastDeadline() const {
    return s_.deadline_s > 0 && ctx_.Elapsed() > s_.deadline_s;
  }
  PendingStep Step(Phase phase, int i);
  bool ReadDue(int i) const;
  StatusOr<Verdict> Read();
  Status RollBack(const PendingStep& bad);
  Status Record();
  void HalveFromBest();

  FitProblem& p_;
  const FitSettings& s_;
  FitContext& ctx_;
  std::vector<AdamGroup> adams_;
  std::vector<std::string> start_names_;
  GoodState good_;    // the last state read finite
  GoodState before_;  // the state before the latest step's update
  PhaseStallTest stall_;
  ValidationStop validation_;
  std::vector<torch::Tensor> best_;  // the best iterate by validation
  int best_iteration_ = 0;
  int halvings_ = 0;  // plateau_halvings taken
  int halve_at_ = 0;  // the step whose read found a plateau
  std::vector<PendingStep> pending_;
  std::vector<double> host_;  // pending_'s values as read, per step
  Clock::time_point saved_ = Clock::now();
  int retries_ = 0;
  bool stalled_ = false;
};

// Evaluates, back-propagates and steps the active groups, keeping the
// state before the update in before_; whether it was finite is read later.
PendingStep FitRun::Step(Phase phase, int i) {
  const auto t0 = Clock::now();
  for (auto& g : p_.groups)
    for (auto& t : g.tensors)
      if (t.grad().defined()) t.mutable_grad().zero_();
  PendingStep st;
  st.phase = phase;
  st.index = i;
  LossTerms terms = p_.evaluate(phase);
  torch::Tensor loss = terms.total.sum();
  const int number = ctx_.done_steps + static_cast<int>(pending_.size());
  auto poison =
      std::find(ctx_.inject_nan_at.begin(), ctx_.inject_nan_at.end(), number);
  if (poison != ctx_.inject_nan_at.end()) {
    loss = loss * std::numeric_limits<double>::quiet_NaN();
    ctx_.inject_nan_at.erase(poison);
  }
  loss.backward();
  st.terms = {terms.mse.detach(), terms.vgg.detach(), terms.total.detach(),
              terms.validation};  // scored without a graph
  st.finite = FiniteFlag(loss, p_, phase);
  before_.Save(p_, adams_);
  if (s_.stop_on_validation) st.before = before_.variables;
  const double factor = LrFactor(s_, i);
  for (size_t k = 0; k < adams_.size(); ++k) {
    if (!Active(p_.groups[k], phase)) continue;
    const bool noise = p_.groups[k].name == kNoiseGroup;
    adams_[k].Step(s_.grad_clip, noise ? factor * s_.noise_lr_scale : factor);
  }
  st.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return st;
}

bool FitRun::ReadDue(int i) const {
  if (static_cast<int>(pending_.size()) >= std::max(1, s_.read_every) ||
      i + 1 >= s_.iterations || PastDeadline())
    return true;
  // A snapshot shows the variables of the step it is taken at.
  const int next = ctx_.done_steps + static_cast<int>(pending_.size());
  return ctx_.snapshot && ctx_.snapshot_every > 0 &&
         next % ctx_.snapshot_every == 0;
}

// Reads the pending steps' flags and losses in one device-to-host copy:
// [finite, mse x B, vgg x B, total x B, validation x B when scored] per step.
StatusOr<FitRun::Verdict> FitRun::Read() {
  std::vector<torch::Tensor> parts;
  for (const auto& st : pending_) {
    parts.push_back(st.finite);
    for (const auto* t :
         {&st.terms.mse, &st.terms.vgg, &st.terms.total, &st.terms.validation})
      if (t->defined()) parts.push_back(t->to(torch::kFloat64).reshape({-1}));
  }
  const torch::Tensor host = ReadToHost(torch::cat(parts));
  host_.assign(host.data_ptr<double>(), host.data_ptr<double>() + host.numel());
  const size_t stride = host_.size() / pending_.size();
  for (size_t j = 0; j < pending_.size(); ++j) {
    if (host_[j * stride] == 0) {
      MG_RETURN_IF_ERROR(RollBack(pending_[j]));
      return Verdict::kRetry;
    }
  }
  retries_ = 0;
  std::swap(good_, before_);
  MG_RETURN_IF_ERROR(Record());
  return stalled_ ? Verdict::kStop : Verdict::kGo;
}

// Back to the last state read finite with halved step sizes; the steps
// since are taken again.
Status FitRun::RollBack(const PendingStep& bad) {
  ++ctx_.nonfinite_events;
  // Restored first: a failed fit leaves the last good variables too.
  RestoreVariables(p_, good_.variables);
  for (size_t k = 0; k < adams_.size(); ++k) {
    adams_[k].SetState(good_.adams[k]);
    adams_[k].set_lr(adams_[k].lr() * 0.5);
  }
  if (++retries_ > s_.max_nonfinite_retries) {
    return AbortedError("non-finite loss or gradient in " + s_.stage +
                        " (start " + s_.start + ") at iteration " +
                        std::to_string(bad.index) + " persisted after " +
                        std::to_string(s_.max_nonfinite_retries) +
                        " retries with halved step sizes");
  }
  ReportWarning(s_, bad.index + 1,
                "non-finite step: restored last good state, lr halved", ctx_);
  return OkStatus();
}

// On a plateau of the validation score: back to its best iterate, where
// the rate was still making progress, at half the rate.
void FitRun::HalveFromBest() {
  RestoreVariables(p_, best_);
  for (auto& a : adams_) a.set_lr(a.lr() * 0.5);
  good_.Save(p_, adams_);
  validation_.Restart(halve_at_, s_.halving_patience);
  ++halvings_;
  halve_at_ = 0;
}

// History, progress, checkpoint and stop test of the steps just read.
Status FitRun::Record() {
  const size_t batch = start_names_.size();
  const size_t stride = host_.size() / pending_.size();
  const bool scored = stride == 1 + 4 * batch;
  bool checkpoint_due = false;
  for (size_t j = 0; j < pending_.size(); ++j) {
    const PendingStep& st = pending_[j];
    const double* v = host_.data() + j * stride + 1;
    StepRecord step;
    step.phase = st.phase;
    step.iteration = st.index + 1;
    step.mse.assign(v, v + batch);
    step.vgg.assign(v + batch, v + 2 * batch);
    step.total.assign(v + 2 * batch, v + 3 * batch);
    if (scored) step.validation.assign(v + 3 * batch, v + 4 * batch);
    step.seconds = st.seconds;
    const double total = RecordStep(p_, s_, start_names_, step, ctx_);
    checkpoint_due =
        checkpoint_due ||
        (s_.checkpoint_every > 0 && step.iteration % s_.checkpoint_every == 0);
    if (s_.adaptive && s_.stop_on_validation && scored) {
      const double score =
          *std::min_element(step.validation.begin(), step.validation.end());
      if (validation_.Add(step.iteration, score)) {
        best_ = st.before;
        best_iteration_ = step.iteration;
      }
      if (!stalled_ && halve_at_ == 0 && step.iteration >= s_.min_iterations &&
          validation_.Converged(step.iteration)) {
        if (halvings_ < s_.plateau_halvings)
          halve_at_ = step.iteration;
        else
          stalled_ = true;
      }
    } else if (s_.adaptive) {
      stall_.Add(st.phase, total);
      stalled_ = stalled_ ||
                 (step.iteration >= s_.min_iterations && stall_.AllStalled());
    }
  }
  const int done = pending_.back().index + 1;
  pending_.clear();
  if (halve_at_ > 0) HalveFromBest();
  const double since =
      std::chrono::duration<double>(Clock::now() - saved_).count();
  if (s_.checkpoint_path.empty() || s_.checkpoint_every <= 0 ||
      !(checkpoint_due || since >= kMaxSecondsBetweenCheckpoints))
    return OkStatus();
  MG_RETURN_IF_ERROR(SaveFitCheckpoint(s_.checkpoint_path, done, p_, adams_));
  saved_ = Clock::now();
  return OkStatus();
}

StatusOr<FitOutcome> FitRun::Run() {
  int i = LoadFitCheckpoint(s_.checkpoint_path, p_, adams_);
  saved_ = Clock::now();
  good_.Save(p_, adams_);
  Phase phase = p_.single_phase;
  for (; i < s_.iterations; ++i) {
    if (ctx_.cancel && ctx_.cancel->cancelled())
      return CancelledError("cancelled at " + s_.stage + " iteration " +
                            std::to_string(i));
    if (pending_.empty() && PastDeadline()) break;
    phase = p_.alternates
                ? PhaseAt(s_.schedule, s_.phase_steps, i, s_.iterations)
                : p_.single_phase;
    pending_.push_back(Step(phase, i));
    if (!ReadDue(i)) continue;
    const int first = pending_.front().index;
    MG_ASSIGN_OR_RETURN(const Verdict verdict, Read());
    if (verdict == Verdict::kRetry) {
      pending_.clear();
      i = first - 1;  // taken again from the restored state
    } else if (verdict == Verdict::kStop) {
      ++i;
      break;
    }
  }
  const bool keep_last = s_.last_after_halvings && halvings_ > 0;
  if (!best_.empty() && !keep_last) RestoreVariables(p_, best_);
  FitOutcome out = EvaluateNow(p_, phase);
  out.best_iteration = best_.empty() || keep_last ? 0 : best_iteration_;
  bool final_ok = true;
  for (double t : out.total) final_ok = final_ok && std::isfinite(t);
  if (!final_ok) {  // the last step went bad: keep the last good variables
    ++ctx_.nonfinite_events;
    RestoreVariables(p_, good_.variables);
    out = EvaluateNow(p_, phase);
  }
  out.iterations = i;
  return out;
}

}  // namespace

const char* PhaseName(Phase phase) {
  switch (phase) {
    case Phase::kWPlus:
      return "wplus";
    case Phase::kNoise:
      return "noise";
    case Phase::kJoint:
      return "joint";
    case Phase::kPixels:
      return "pixels";
  }
  return "?";
}

Phase PhaseAt(PhaseSchedule schedule, int phase_steps, int i, int total) {
  switch (schedule) {
    case PhaseSchedule::kJoint:
      return Phase::kJoint;
    case PhaseSchedule::kSequential:
      return i < total / 2 ? Phase::kWPlus : Phase::kNoise;
    case PhaseSchedule::kAlternate:
      return (i % (2 * phase_steps)) < phase_steps ? Phase::kWPlus
                                                   : Phase::kNoise;
  }
  return Phase::kJoint;
}

double LrFactor(const FitSettings& s, int i) {
  double f = 1;
  if (i < s.warmup_steps) f = double(i + 1) / s.warmup_steps;
  if (s.lr_decay == LrDecay::kCosine && s.iterations > 1) {
    const double t = std::min(1.0, double(i) / (s.iterations - 1));
    f *= s.lr_final + (1 - s.lr_final) * 0.5 * (1 + std::cos(M_PI * t));
  }
  return f;
}

double FitContext::Elapsed() const {
  return std::chrono::duration<double>(Clock::now() - job_start).count();
}

FitOutcome EvaluateNow(FitProblem& problem, Phase phase) {
  torch::NoGradGuard no_grad;
  LossTerms terms = problem.evaluate(phase);
  const int64_t batch = terms.total.numel();
  const torch::Tensor host =
      ReadToHost(torch::cat({terms.mse.to(torch::kFloat64).reshape({-1}),
                             terms.vgg.to(torch::kFloat64).reshape({-1}),
                             terms.total.to(torch::kFloat64).reshape({-1})}));
  const double* v = host.data_ptr<double>();
  FitOutcome out;
  out.mse.assign(v, v + batch);
  out.vgg.assign(v + batch, v + 2 * batch);
  out.total.assign(v + 2 * batch, v + 3 * batch);
  return out;
}

StatusOr<FitOutcome> RunFit(FitProblem& problem, const FitSettings& settings,
                            FitContext& ctx) {
  return FitRun(problem, settings, ctx).Run();
}

}  // namespace mg
