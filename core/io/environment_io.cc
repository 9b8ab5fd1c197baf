#include "core/io/environment_io.h"

#include <torch/torch.h>

#include "core/engine/studio_environment.h"
#include "core/io/hdr_image_io.h"

namespace mg {

StatusOr<torch::Tensor> LoadEnvironmentRadiance(const std::string& source) {
  if (source == kDefaultEnvironment) return StudioEnvironment();
  MG_ASSIGN_OR_RETURN(torch::Tensor radiance, ReadHdrImage(source));
  if (radiance.size(2) != 2 * radiance.size(1)) {
    return InvalidArgumentError(
        "environment map " + source + " is " +
        std::to_string(radiance.size(2)) + "x" +
        std::to_string(radiance.size(1)) +
        "; an equirectangular map is twice as wide as it is tall");
  }
  return radiance;
}

}  // namespace mg
