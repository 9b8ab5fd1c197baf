// Writes a reconstruction to a folder: final maps at the top, each stage's
// maps in a subfolder per resolution (public layout), lossless floats,
// re-renders of the inputs, the loss history (CSV + PNG plot), summary.json.
#pragma once

#include <string>

#include "core/engine/capture.h"
#include "core/engine/optim/reconstruct.h"
#include "core/engine/status.h"

namespace mg {

Status WriteReconstruction(const ReconstructResult& result,
                           const std::string& out_dir);

}  // namespace mg
