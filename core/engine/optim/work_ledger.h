// A job's optimiser work for its ETA: planned, done and the seconds it
// took, per kind of step. A unit is one step of one start at the working
// resolution; a step of B starts at resolution r costs B (r / working)^2.
#pragma once

namespace mg {

enum class WorkKind { kLatent, kPixels };

// CPU priors per unit (a 256^2 step), until the job has timed its own.
inline constexpr double kLatentUnitPriorS = 0.8;
inline constexpr double kPixelUnitPriorS = 0.02;

struct WorkLedger {
  double planned[2] = {0, 0};
  double done[2] = {0, 0};
  double seconds[2] = {0, 0};

  void Record(WorkKind kind, double units, double step_seconds) {
    done[int(kind)] += units;
    seconds[int(kind)] += step_seconds;
  }
  // Remaining planned work at the rates measured so far; a kind not yet
  // timed runs at the other kind's rate scaled by the priors' ratio.
  double RemainingSeconds() const {
    const double prior[2] = {kLatentUnitPriorS, kPixelUnitPriorS};
    double rate[2];
    for (int k = 0; k < 2; ++k)
      rate[k] = done[k] > 0 ? seconds[k] / done[k] : -1;
    for (int k = 0; k < 2; ++k)
      if (rate[k] < 0)
        rate[k] =
            rate[1 - k] >= 0 ? rate[1 - k] * prior[k] / prior[1 - k] : prior[k];
    double s = 0;
    for (int k = 0; k < 2; ++k)
      if (planned[k] > done[k]) s += (planned[k] - done[k]) * rate[k];
    return s;
  }
};

}  // namespace mg
