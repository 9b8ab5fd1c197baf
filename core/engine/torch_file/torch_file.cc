#include "core/engine/torch_file/torch_file.h"

#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <unordered_map>

#include "core/engine/torch_file/pickle_machine.h"
#include "core/engine/torch_file/zip_archive.h"

namespace mg::torch_file {
namespace {

using K = Value::Kind;

// torch.save's legacy container opens with a pickled magic number.
constexpr unsigned char kLegacyMagic[] = {0x80, 0x02, 0x8a, 0x0a, 0x6c,
                                          0xfc, 0x9c, 0x46, 0xf9, 0x20,
                                          0x6a, 0xa8, 0x50, 0x19, 0x2e};
constexpr int64_t kLegacyProtocol = 1001;

StatusOr<torch::ScalarType> StorageDtype(const std::string& global) {
  static const std::map<std::string, torch::ScalarType> kTypes = {
      {"torch.FloatStorage", torch::kFloat32},
      {"torch.DoubleStorage", torch::kFloat64},
      {"torch.HalfStorage", torch::kFloat16},
      {"torch.BFloat16Storage", torch::kBFloat16},
      {"torch.LongStorage", torch::kInt64},
      {"torch.IntStorage", torch::kInt32},
      {"torch.ShortStorage", torch::kInt16},
      {"torch.CharStorage", torch::kInt8},
      {"torch.ByteStorage", torch::kUInt8},
      {"torch.BoolStorage", torch::kBool},
  };
  auto it = kTypes.find(global);
  if (it == kTypes.end()) {
    return UnimplementedError("unsupported storage type " + global);
  }
  return it->second;
}

bool IsSupportedLocation(const std::string& location) {
  if (location == "cpu" || location == "cuda") return true;
  if (location.rfind("cuda:", 0) != 0 || location.size() == 5) return false;
  for (size_t i = 5; i < location.size(); ++i) {
    if (location[i] < '0' || location[i] > '9') return false;
  }
  return true;
}

// The storages one file refers to, keyed by their archive key.
class StorageTable {
 public:
  // `fill` reads a new storage's bytes (zip) or leaves them for later (legacy).
  using Fill = std::function<Status(const std::string& key, torch::Tensor&)>;
  StorageTable(size_t pid_size, uint64_t max_bytes, Fill fill)
      : pid_size_(pid_size), max_bytes_(max_bytes), fill_(std::move(fill)) {}

  StatusOr<ValuePtr> Load(const ValuePtr& pid) {
    const auto& f = pid->items;
    if (!pid->is(K::kTuple) || f.size() != pid_size_ || !f[0]->is(K::kString) ||
        f[0]->text != "storage" || !f[1]->is(K::kGlobal) ||
        !f[2]->is(K::kString) || !f[3]->is(K::kString) || !f[4]->is(K::kInt)) {
      return DataLossError("malformed storage persistent id");
    }
    if (pid_size_ == 6 && !f[5]->is(K::kNone)) {
      return UnimplementedError("legacy storage views are not supported");
    }
    const std::string& key = f[2]->text;
    auto it = storages_.find(key);
    if (it != storages_.end()) return it->second;
    MG_ASSIGN_OR_RETURN(torch::ScalarType dtype, StorageDtype(f[1]->text));
    if (!IsSupportedLocation(f[3]->text)) {
      return UnimplementedError("unsupported storage location '" + f[3]->text +
                                "' (expected cpu or cuda:N)");
    }
    const int64_t numel = f[4]->integer;
    const uint64_t elem = c10::elementSize(dtype);
    if (numel < 0 || uint64_t(numel) > max_bytes_ / elem) {
      return DataLossError("storage '" + key + "' claims " +
                           std::to_string(numel) +
                           " elements, more than the file holds");
    }
    ValuePtr storage = Value::Make(K::kStorage);
    storage->tensor = torch::empty({numel}, torch::TensorOptions(dtype));
    MG_RETURN_IF_ERROR(fill_(key, storage->tensor));
    storages_[key] = storage;
    return storage;
  }

  const std::unordered_map<std::string, ValuePtr>& storages() const {
    return storages_;
  }

 private:
  size_t pid_size_;
  uint64_t max_bytes_;
  Fill fill_;
  std::unordered_map<std::string, ValuePtr> storages_;
};

StatusOr<std::vector<int64_t>> IntTuple(const ValuePtr& v, const char* what) {
  if (!v->is_sequence()) {
    return DataLossError(std::string("tensor ") + what + " is not a tuple");
  }
  std::vector<int64_t> out;
  for (const auto& item : v->items) {
    if (!item->is(K::kInt) || item->integer < 0) {
      return DataLossError(std::string("tensor ") + what +
                           " holds a non-integer or negative entry");
    }
    out.push_back(item->integer);
  }
  return out;
}

// torch._utils._rebuild_tensor_v2(storage, offset, size, stride, grad, ...)
StatusOr<ValuePtr> RebuildTensor(const std::vector<ValuePtr>& a) {
  if (a.size() < 4 || !a[0]->is(K::kStorage) || !a[1]->is(K::kInt)) {
    return DataLossError("malformed _rebuild_tensor arguments");
  }
  MG_ASSIGN_OR_RETURN(std::vector<int64_t> size, IntTuple(a[2], "size"));
  MG_ASSIGN_OR_RETURN(std::vector<int64_t> stride, IntTuple(a[3], "stride"));
  if (size.size() != stride.size()) {
    return DataLossError("tensor size and stride differ in length");
  }
  const torch::Tensor& storage = a[0]->tensor;
  const int64_t offset = a[1]->integer;
  int64_t last = offset;
  bool empty = false;
  for (size_t d = 0; d < size.size(); ++d) {
    if (size[d] == 0) empty = true;
    last += (size[d] - 1) * stride[d];
  }
  if (offset < 0 || (!empty && last >= storage.numel())) {
    return DataLossError("tensor view exceeds its storage (" +
                         std::to_string(storage.numel()) + " elements)");
  }
  ValuePtr out = Value::Make(K::kTensor);
  out->tensor = empty ? torch::empty(size, storage.options())
                      : storage.as_strided(size, stride, offset);
  out->requires_grad = a.size() > 4 && a[4]->is(K::kBool) && a[4]->boolean;
  return out;
}

StatusOr<ValuePtr> Reduce(const ValuePtr& callable, const ValuePtr& args) {
  const std::string& name = callable->text;
  const auto& a = args->items;
  if (name == "torch._utils._rebuild_tensor_v2" ||
      name == "torch._utils._rebuild_tensor") {
    return RebuildTensor(a);
  }
  if (name == "torch._utils._rebuild_parameter" ||
      name == "torch._utils._rebuild_parameter_with_state") {
    if (a.size() < 2 || !a[0]->is(K::kTensor)) {
      return DataLossError("malformed _rebuild_parameter arguments");
    }
    ValuePtr out = Value::Make(K::kTensor);
    out->tensor = a[0]->tensor;
    out->requires_grad = a[1]->is(K::kBool) && a[1]->boolean;
    return out;
  }
  if (name == "torch._tensor._rebuild_from_type_v2") {
    if (a.size() < 3 || !a[0]->is(K::kGlobal) || !a[2]->is(K::kTuple)) {
      return DataLossError("malformed _rebuild_from_type_v2 arguments");
    }
    return Reduce(a[0], a[2]);
  }
  return UnimplementedError("unsupported global " + name +
                            " (only tensors, lists and dicts can be loaded)");
}

StatusOr<ValuePtr> LoadZip(const std::string& path, uint64_t file_size) {
  MG_ASSIGN_OR_RETURN(std::unique_ptr<ZipArchive> zip, ZipArchive::Open(path));
  std::string prefix;
  for (const auto& name : zip->names()) {
    const size_t slash = name.find('/');
    if (slash != std::string::npos && name.substr(slash) == "/data.pkl") {
      prefix = name.substr(0, slash);
      break;
    }
    if (name.size() > 14 && name.substr(name.size() - 14) == "/constants.pkl") {
      return UnimplementedError(
          "a TorchScript archive (torch.jit.save), not a torch.save file");
    }
  }
  if (prefix.empty()) {
    return DataLossError(
        "zip archive without an <archive>/data.pkl member: not a torch.save "
        "file");
  }
  MG_ASSIGN_OR_RETURN(std::string pickle,
                      zip->ReadString(*zip->Find(prefix + "/data.pkl")));
  StorageTable table(
      5, file_size, [&](const std::string& key, torch::Tensor& t) -> Status {
        const std::string member = prefix + "/data/" + key;
        const ZipMember* m = zip->Find(member);
        if (!m) return DataLossError("missing member " + member);
        if (m->size != uint64_t(t.nbytes())) {
          return DataLossError("member " + member + " has " +
                               std::to_string(m->size) + " bytes, expected " +
                               std::to_string(t.nbytes()));
        }
        return zip->ReadInto(*m, t.data_ptr());
      });
  PickleHooks hooks;
  hooks.persistent_load = [&](const ValuePtr& pid) { return table.Load(pid); };
  hooks.reduce = Reduce;
  return RunPickle(pickle.data(), pickle.size(), hooks, nullptr);
}

StatusOr<ValuePtr> LoadLegacy(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(file)),
                          std::istreambuf_iterator<char>());
  size_t pos = sizeof(kLegacyMagic);
  PickleHooks plain;
  auto next = [&](const PickleHooks& hooks) -> StatusOr<ValuePtr> {
    size_t used = 0;
    if (pos > bytes.size()) return DataLossError("truncated legacy file");
    MG_ASSIGN_OR_RETURN(
        ValuePtr v,
        RunPickle(bytes.data() + pos, bytes.size() - pos, hooks, &used));
    pos += used;
    return v;
  };
  MG_ASSIGN_OR_RETURN(ValuePtr protocol, next(plain));
  if (!protocol->is(K::kInt) || protocol->integer != kLegacyProtocol) {
    return DataLossError("unsupported legacy protocol version");
  }
  MG_ASSIGN_OR_RETURN(ValuePtr sys_info, next(plain));
  if (!sys_info->is(K::kDict)) return DataLossError("malformed legacy header");
  for (const auto& [k, v] : sys_info->entries) {
    if (k->is(K::kString) && k->text == "little_endian" && v->is(K::kBool) &&
        !v->boolean) {
      return UnimplementedError("big-endian legacy files are not supported");
    }
  }
  StorageTable table(6, bytes.size(), [](const std::string&, torch::Tensor&) {
    return OkStatus();
  });
  PickleHooks hooks;
  hooks.persistent_load = [&](const ValuePtr& pid) { return table.Load(pid); };
  hooks.reduce = Reduce;
  MG_ASSIGN_OR_RETURN(ValuePtr root, next(hooks));
  MG_ASSIGN_OR_RETURN(ValuePtr keys, next(plain));
  if (!keys->is(K::kList))
    return DataLossError("malformed legacy storage list");
  size_t filled = 0;
  for (const auto& key : keys->items) {
    auto it = key->is(K::kString) ? table.storages().find(key->text)
                                  : table.storages().end();
    if (it == table.storages().end()) {
      return DataLossError("legacy storage list names an unknown storage");
    }
    torch::Tensor& t = it->second->tensor;
    if (bytes.size() - pos < 8) {
      return DataLossError("truncated legacy file (storage " + key->text + ")");
    }
    int64_t numel = 0;
    std::memcpy(&numel, bytes.data() + pos, 8);
    pos += 8;
    if (numel != t.numel()) {
      return DataLossError("legacy storage " + key->text + " holds " +
                           std::to_string(numel) + " elements, expected " +
                           std::to_string(t.numel()));
    }
    if (bytes.size() - pos < uint64_t(t.nbytes())) {
      return DataLossError("truncated legacy file (storage " + key->text + ")");
    }
    std::memcpy(t.data_ptr(), bytes.data() + pos, t.nbytes());
    pos += t.nbytes();
    ++filled;
  }
  if (filled != table.storages().size()) {
    return DataLossError("legacy file lacks the data of some storages");
  }
  return root;
}

StatusOr<ValuePtr> LoadAny(const std::string& path) {
  std::ifstream file(path, std::ios::binary | std::ios::ate);
  if (!file) return NotFoundError("cannot open file");
  const auto size = static_cast<uint64_t>(file.tellg());
  unsigned char head[sizeof(kLegacyMagic)] = {};
  file.seekg(0);
  file.read(reinterpret_cast<char*>(head), sizeof(head));
  const size_t got = static_cast<size_t>(file.gcount());
  if (got >= 4 && std::memcmp(head, "PK\x03\x04", 4) == 0) {
    return LoadZip(path, size);
  }
  if (got == sizeof(head) &&
      std::memcmp(head, kLegacyMagic, sizeof(head)) == 0) {
    return LoadLegacy(path);
  }
  return InvalidArgumentError(
      "not a torch.save file (neither a zip archive nor the legacy pickle "
      "container; " +
      std::to_string(size) + " bytes)");
}

std::string Describe(const ValuePtr& v) { return KindName(v->kind); }

}  // namespace

StatusOr<ValuePtr> Load(const std::string& path) {
  try {
    auto result = LoadAny(path);
    if (!result.ok()) return result.status().WithContext(path);
    return result;
  } catch (const std::exception& e) {
    return InternalError(path + ": " + e.what());
  }
}

StatusOr<std::map<std::string, torch::Tensor>> LoadStateDict(
    const std::string& path) {
  MG_ASSIGN_OR_RETURN(ValuePtr root, Load(path));
  if (!root->is(K::kDict)) {
    return InvalidArgumentError(path + ": expected a state dict, found a " +
                                Describe(root));
  }
  std::map<std::string, torch::Tensor> out;
  for (const auto& [k, v] : root->entries) {
    if (!k->is(K::kString)) {
      return InvalidArgumentError(path + ": state dict key is a " +
                                  Describe(k));
    }
    if (!v->is(K::kTensor)) {
      return InvalidArgumentError(path + ": state dict entry '" + k->text +
                                  "' is a " + Describe(v) + ", not a tensor");
    }
    out[k->text] = v->tensor;
  }
  return out;
}

StatusOr<torch::Tensor> LoadTensor(const std::string& path) {
  MG_ASSIGN_OR_RETURN(ValuePtr root, Load(path));
  if (!root->is(K::kTensor)) {
    return InvalidArgumentError(path + ": expected a tensor, found a " +
                                Describe(root));
  }
  return root->tensor;
}

StatusOr<std::vector<torch::Tensor>> LoadTensorList(const std::string& path) {
  MG_ASSIGN_OR_RETURN(ValuePtr root, Load(path));
  if (!root->is_sequence()) {
    return InvalidArgumentError(
        path + ": expected a list of tensors, found a " + Describe(root));
  }
  std::vector<torch::Tensor> out;
  for (size_t i = 0; i < root->items.size(); ++i) {
    if (!root->items[i]->is(K::kTensor)) {
      return InvalidArgumentError(path + ": list entry " + std::to_string(i) +
                                  " is a " + Describe(root->items[i]) +
                                  ", not a tensor");
    }
    out.push_back(root->items[i]->tensor);
  }
  return out;
}

}  // namespace mg::torch_file
