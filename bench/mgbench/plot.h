// PNG plots of error against wall-clock time (OpenCV; I/O builds only).
#pragma once

#include <string>
#include <vector>

#include "bench/mgbench/curve.h"
#include "core/engine/status.h"

namespace mg::bench {

// One PNG per scene (a curve per config) and one per config (a curve per
// scene): held-out RMSE, log scale, against seconds. Files go to
// DIR/plots/{scene,config}-NAME.png.
Status WriteErrorPlots(const std::vector<RunRecord>& runs,
                       const std::string& dir);

struct Curve {
  std::string label;
  std::vector<double> x, y;  // y > 0 (log scale)
};

// A log-y line plot with a legend.
Status WriteLinePlot(const std::vector<Curve>& curves, const std::string& title,
                     const std::string& x_label, const std::string& y_label,
                     const std::string& path);

}  // namespace mg::bench
