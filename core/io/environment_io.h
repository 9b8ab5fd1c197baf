// Where relit renders get their environment: a file or the built-in studio.
#pragma once

#include <torch/types.h>

#include <string>

#include "core/engine/status.h"

namespace mg {

// The word that selects the built-in studio (studio_environment.h).
inline constexpr char kDefaultEnvironment[] = "default";

// Linear radiance [3,H,2H]: the studio for "default", else the .hdr/.exr
// file, checked for the equirectangular 2:1 shape.
StatusOr<torch::Tensor> LoadEnvironmentRadiance(const std::string& source);

}  // namespace mg
