// The initialisations of the latent optimisation and the test that decides
// whether a scene needs the specular one.
#pragma once

#include <torch/types.h>

#include <string>

#include "core/engine/model.h"
#include "core/engine/optim/latent_problem.h"
#include "core/engine/status.h"

namespace mg {

// The mean latent with zero noise (public "avg").
LatentStart MeanStart(const Model& model);

// z ~ N(0, I) through mapping and truncation, N(0,1) noise (public "[]").
LatentStart RandomStart(const Model& model);

// The low-roughness specular start: the latent_const files when present,
// else derived once by embedding a constant glossy map set into W+ and noise
// and cached under cache_dir keyed by the generator's SHA-256.
StatusOr<LatentStart> SpecularStart(const Model& model,
                                    const std::string& cache_dir);

// True when the photos [N,3,H,W] show a flash highlight: in at least half of
// the views the 99.9th luminance percentile exceeds kRatio x the median.
bool ShowsHighlights(const torch::Tensor& photos);

}  // namespace mg
