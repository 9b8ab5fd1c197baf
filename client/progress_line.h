// The watch's progress bar for one optimisation step, fitted to the
// terminal: "[#####.....] optimise public 120/300 total=0.0012 eta 3m 5s".
#pragma once

#include <string>
#include <vector>

#include "materialgan/v1/materialgan.pb.h"

namespace mg::client {

namespace pb = ::materialgan::v1;

// "120/300", or "120" when the stage has no budget.
std::string StepCount(const pb::JobEvent& e);

// The event's loss terms as "total=0.0012", in the order shown.
std::vector<std::string> LossTerms(const pb::JobEvent& e);

// The bar line for a step event, at most `columns` - 1 columns wide (the
// last column would wrap on some terminals). What does not fit goes in
// this order: the loss terms (last first), the start, the ETA, the stage,
// then the bar itself; the step count stays. `colour`: the done part green.
std::string ProgressLine(const pb::JobEvent& e, int columns, bool colour);

}  // namespace mg::client
