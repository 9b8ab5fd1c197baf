// The public materialgan.pth layout (docs/model-format.md): architecture
// inference from tensor shapes, the expected key/shape table of an
// architecture, and validation with errors naming key and shapes.
#pragma once

#include <string>
#include <vector>

#include "core/engine/status.h"
#include "core/engine/stylegan2/generator.h"

namespace mg::stylegan2 {

struct KeySpec {
  std::string name;
  std::vector<int64_t> shape;
  bool parameter = true;  // false: buffer (w_avg, noise, blur kernels)
};

// The number of synthesis blocks (resolution 4 .. 4 * 2^(n-1)) and
// channels, w_dim, z_dim, mapping width, image channels and mapping depth,
// each taken by a majority vote over the tensors that carry it, so that one
// wrong shape is reported against its own key. z comes from dense0's input,
// the mapping width from the inner dense layers, w from the last dense
// layer, w_avg and the style affines.
StatusOr<Architecture> InferArchitecture(const StateDict& state);

// Every key the file must contain (131 at 256^2), in registration order.
std::vector<KeySpec> ExpectedLayout(const Architecture& arch);

// Missing, unexpected, mis-shaped, non-float or non-finite entries.
Status ValidateStateDict(const StateDict& state, const Architecture& arch);

std::string ShapeString(const std::vector<int64_t>& shape);

}  // namespace mg::stylegan2
