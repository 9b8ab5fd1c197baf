// A PNG plot of the loss history (log scale, one curve per start and term).
#pragma once

#include <string>
#include <vector>

#include "core/engine/optim/reconstruct.h"
#include "core/engine/status.h"

namespace mg {

Status WriteLossPlot(const std::vector<LossRecord>& history,
                     const std::string& path);

}  // namespace mg
