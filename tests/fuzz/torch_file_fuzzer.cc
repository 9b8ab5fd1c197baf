// Files written by torch.save (zip and legacy pickle containers), as the
// model loader reads them.
#include <cstdint>

#include "core/engine/torch_file/torch_file.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = mg::fuzz::WriteInput("weights.pth", data, size);
  auto loaded = mg::torch_file::Load(path);
  if (!loaded.ok()) {
    mg::fuzz::CheckRefusal(loaded.status(), "weights.pth");
    return 0;
  }
  // What loads as a value either reads as a state dict of defined tensors or
  // is refused as one, never half of each.
  auto dict = mg::torch_file::LoadStateDict(path);
  if (!dict.ok()) {
    mg::fuzz::CheckRefusal(dict.status());
    return 0;
  }
  for (const auto& [name, tensor] : *dict) {
    if (name.empty() || !tensor.defined()) __builtin_trap();
  }
  return 0;
}
