// A small pickle virtual machine for what torch.save emits (protocol 2, plus
// the few protocol 3/4 opcodes newer writers use). Class instantiation is
// never generic: GLOBAL only names things, REDUCE hands them to a hook.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

#include "core/engine/status.h"
#include "core/engine/torch_file/pickle_value.h"

namespace mg::torch_file {

struct PickleHooks {
  // Resolves a persistent id (BINPERSID) to a storage.
  std::function<StatusOr<ValuePtr>(const ValuePtr& pid)> persistent_load;
  // Calls `callable` (a kGlobal) with the tuple `args` (REDUCE / NEWOBJ).
  std::function<StatusOr<ValuePtr>(const ValuePtr& callable,
                                   const ValuePtr& args)>
      reduce;
};

// Runs one pickle starting at data[0]; *consumed receives the bytes used
// (through STOP). Errors name the opcode and its offset.
StatusOr<ValuePtr> RunPickle(const char* data, size_t size,
                             const PickleHooks& hooks, size_t* consumed);

}  // namespace mg::torch_file
