// The project's own default environment: a photo studio with a soft
// gradient dome, a dark floor and three soft boxes (key, fill, top), so
// relit previews work with nothing downloaded.
#pragma once

#include <torch/types.h>

namespace mg {

// Linear RGB radiance [3,height,2 height] float32 in the equirectangular
// layout of environment_map.h. Its irradiance on the material (normal +z)
// is about pi, so a white diffuse albedo renders near 1.
torch::Tensor StudioEnvironment(int64_t height = 128);

}  // namespace mg
