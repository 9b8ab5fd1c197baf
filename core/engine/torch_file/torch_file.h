// Reading files written by torch.save without Python: the zip container
// (torch >= 1.6) and the legacy pickle container. Only tensors, storages,
// lists, tuples and (Ordered)dicts are understood, as with
// torch.load(weights_only=True). Storages tagged cpu or cuda:N load to CPU.
#pragma once

#include <torch/types.h>

#include <map>
#include <string>
#include <vector>

#include "core/engine/status.h"
#include "core/engine/torch_file/pickle_value.h"

namespace mg::torch_file {

// The whole pickled object. Errors are prefixed with `path`.
StatusOr<ValuePtr> Load(const std::string& path);

// A dict of name -> tensor (a state dict).
StatusOr<std::map<std::string, torch::Tensor>> LoadStateDict(
    const std::string& path);

// A single tensor.
StatusOr<torch::Tensor> LoadTensor(const std::string& path);

// A list or tuple of tensors.
StatusOr<std::vector<torch::Tensor>> LoadTensorList(const std::string& path);

}  // namespace mg::torch_file
