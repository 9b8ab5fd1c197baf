// The objects a torch.save pickle can describe, as a small tagged tree.
#pragma once

#include <torch/types.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace mg::torch_file {

struct Value;
using ValuePtr = std::shared_ptr<Value>;

struct Value {
  enum class Kind {
    kNone,
    kBool,
    kInt,
    kFloat,
    kString,
    kBytes,
    kTuple,
    kList,
    kDict,
    kGlobal,   // a class or function reference, text = "module.name"
    kStorage,  // tensor = the 1-D storage
    kTensor,
  };

  Kind kind = Kind::kNone;
  bool boolean = false;
  int64_t integer = 0;
  double real = 0;
  std::string text;                                    // string, bytes, global
  std::vector<ValuePtr> items;                         // tuple, list
  std::vector<std::pair<ValuePtr, ValuePtr>> entries;  // dict, in order
  torch::Tensor tensor;                                // storage, tensor
  bool requires_grad = false;                          // tensor
  int depth = 1;  // nesting depth, bounded so hostile files cannot overflow

  static ValuePtr Make(Kind kind) {
    auto v = std::make_shared<Value>();
    v->kind = kind;
    return v;
  }
  bool is(Kind k) const { return kind == k; }
  bool is_sequence() const {
    return kind == Kind::kTuple || kind == Kind::kList;
  }
};

const char* KindName(Value::Kind kind);

}  // namespace mg::torch_file
