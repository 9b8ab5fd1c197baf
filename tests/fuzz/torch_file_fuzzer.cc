// Files written by torch.save (zip and legacy pickle containers), as the
// model loader reads them.
#include <cstdint>

#include "core/engine/torch_file/torch_file.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = mg::fuzz::WriteInput("weights.pth", data, size);
  (void)mg::torch_file::Load(path);
  return 0;
}
