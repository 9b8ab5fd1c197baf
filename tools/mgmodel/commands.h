// mgmodel subcommands; each returns the process exit status.
#pragma once

#include <cstdint>
#include <string>

namespace mgmodel {

struct GenerateArgs {
  std::string model, latent, noise, out, raw;
};
int Info(const std::string& model);
int Generate(const GenerateArgs& args);

struct SampleArgs {
  std::string model, out;
  int count = 8;
  uint64_t seed = 0;
  bool zero_noise = false;
  double light_power = 1500;
};
int Sample(const SampleArgs& args);

struct MorphArgs {
  std::string model, a, b, noise_a, noise_b, out;
  int steps = 8;
  double light_power = 1500;
};
int Morph(const MorphArgs& args);

}  // namespace mgmodel
