// Image-based lighting of the public BRDF (microfacet.h) by an environment
// map: the diffuse term from the irradiance map, the specular term by
// filtered importance sampling (Colbert and Krivanek, GPU Gems 3 ch. 20):
// K GGX visible-normal samples per point (Heitz, JCGT 2018) on a Hammersley
// set, each looked up in the environment's pyramid at the level whose
// texels cover the solid angle the sample stands for. That trades the noise
// of few samples for a small blur; tests/render/ibl_test.cc measures the
// error against brute-force Monte Carlo.
#pragma once

#include <torch/types.h>

#include "core/engine/environment_map.h"
#include "core/engine/surface_points.h"

namespace mg {

// Linear radiance [3,P] reflected towards the view direction.
torch::Tensor ShadeEnvironment(const EnvironmentMap& env,
                               const SurfacePoints& points, int samples);

}  // namespace mg
