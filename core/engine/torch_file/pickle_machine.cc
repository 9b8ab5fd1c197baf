#include "core/engine/torch_file/pickle_machine.h"

#include <algorithm>
#include <cstring>
#include <unordered_map>
#include <unordered_set>
#include <vector>

namespace mg::torch_file {

const char* KindName(Value::Kind kind) {
  switch (kind) {
    case Value::Kind::kNone:
      return "None";
    case Value::Kind::kBool:
      return "bool";
    case Value::Kind::kInt:
      return "int";
    case Value::Kind::kFloat:
      return "float";
    case Value::Kind::kString:
      return "str";
    case Value::Kind::kBytes:
      return "bytes";
    case Value::Kind::kTuple:
      return "tuple";
    case Value::Kind::kList:
      return "list";
    case Value::Kind::kDict:
      return "dict";
    case Value::Kind::kGlobal:
      return "global";
    case Value::Kind::kStorage:
      return "storage";
    case Value::Kind::kTensor:
      return "tensor";
  }
  return "?";
}

namespace {

constexpr int kMaxDepth = 256;
constexpr size_t kMaxMemo = size_t(1) << 26;
constexpr int64_t kMaxReachVisits = 50'000'000;  // per load (Reaches)

using K = Value::Kind;

class Machine {
 public:
  Machine(const char* data, size_t size, const PickleHooks& hooks)
      : data_(reinterpret_cast<const unsigned char*>(data)),
        size_(size),
        hooks_(hooks) {}

  StatusOr<ValuePtr> Run(size_t* consumed);

 private:
  Status Fail(const std::string& what) const {
    return DataLossError("pickle: " + what + " (opcode 0x" + Hex(op_) +
                         " at byte " + std::to_string(op_pos_) + ")");
  }
  static std::string Hex(unsigned v) {
    const char* d = "0123456789abcdef";
    return std::string{d[(v >> 4) & 15], d[v & 15]};
  }
  Status Need(size_t n) const {
    if (n > size_ - pos_) return Fail("unexpected end of data; truncated file");
    return OkStatus();
  }
  uint64_t ReadLe(size_t n) {
    uint64_t v = 0;
    for (size_t i = 0; i < n; ++i) v |= uint64_t(data_[pos_ + i]) << (8 * i);
    pos_ += n;
    return v;
  }
  StatusOr<std::string> ReadLine() {
    const void* nl = std::memchr(data_ + pos_, '\n', size_ - pos_);
    if (!nl) return Fail("unterminated text line");
    const size_t end = static_cast<const unsigned char*>(nl) - data_;
    std::string line(reinterpret_cast<const char*>(data_ + pos_), end - pos_);
    pos_ = end + 1;
    return line;
  }
  StatusOr<ValuePtr> Pop() {
    if (stack_.empty() || (!marks_.empty() && stack_.size() <= marks_.back())) {
      return Fail("stack underflow; corrupt pickle");
    }
    ValuePtr v = std::move(stack_.back());
    stack_.pop_back();
    return v;
  }
  StatusOr<ValuePtr> Top() {
    if (stack_.empty()) return Fail("stack underflow; corrupt pickle");
    return stack_.back();
  }
  StatusOr<std::vector<ValuePtr>> PopMark() {
    if (marks_.empty()) return Fail("no MARK on the stack; corrupt pickle");
    const size_t m = marks_.back();
    marks_.pop_back();
    std::vector<ValuePtr> items(std::make_move_iterator(stack_.begin() + m),
                                std::make_move_iterator(stack_.end()));
    stack_.resize(m);
    return items;
  }
  Status PushContainer(K kind, std::vector<ValuePtr> items) {
    ValuePtr v = Value::Make(kind);
    for (const auto& item : items)
      v->depth = std::max(v->depth, item->depth + 1);
    if (v->depth > kMaxDepth) return Fail("objects nested too deeply");
    v->items = std::move(items);
    stack_.push_back(std::move(v));
    return OkStatus();
  }
  Status Push(ValuePtr v) {
    stack_.push_back(std::move(v));
    return OkStatus();
  }
  Status PushInt(int64_t i) {
    ValuePtr v = Value::Make(K::kInt);
    v->integer = i;
    return Push(std::move(v));
  }
  Status PushText(K kind, size_t n) {
    MG_RETURN_IF_ERROR(Need(n));
    ValuePtr v = Value::Make(kind);
    v->text.assign(reinterpret_cast<const char*>(data_ + pos_), n);
    pos_ += n;
    return Push(std::move(v));
  }
  Status PushSizedText(K kind, size_t length_bytes) {
    MG_RETURN_IF_ERROR(Need(length_bytes));
    return PushText(kind, ReadLe(length_bytes));
  }
  // True when `target` is `from` or inside it: adding `from` to `target`
  // would make a cycle of shared pointers, which is never freed (a memo
  // reference can put a list into itself; torch.save never writes one).
  // Also true once the walks of one load have visited kMaxReachVisits
  // objects, so a hostile graph cannot make the checks quadratic.
  bool Reaches(const ValuePtr& from, const Value* target) {
    std::vector<const Value*> todo = {from.get()};
    std::unordered_set<const Value*> seen;
    while (!todo.empty()) {
      const Value* v = todo.back();
      todo.pop_back();
      if (v == target || ++reach_visits_ > kMaxReachVisits) return true;
      if (!seen.insert(v).second) continue;
      for (const auto& item : v->items) todo.push_back(item.get());
      for (const auto& [key, value] : v->entries) {
        todo.push_back(key.get());
        todo.push_back(value.get());
      }
    }
    return false;
  }
  Status AddToContainer(const ValuePtr& target, std::vector<ValuePtr> items,
                        bool pairs) {
    int depth = target->depth;
    for (const auto& item : items) {
      if (Reaches(item, target.get())) {
        return Fail(
            "an object contains itself (or the object graph is too "
            "large to check)");
      }
      depth = std::max(depth, item->depth + 1);
    }
    if (depth > kMaxDepth) return Fail("objects nested too deeply");
    target->depth = depth;
    if (pairs) {
      if (!target->is(K::kDict)) {
        return Fail(std::string("SETITEM(S) on a ") + KindName(target->kind));
      }
      if (items.size() % 2) return Fail("odd number of dict items");
      for (size_t i = 0; i < items.size(); i += 2) {
        target->entries.emplace_back(items[i], items[i + 1]);
      }
    } else {
      if (!target->is(K::kList)) {
        return Fail(std::string("APPEND(S) on a ") + KindName(target->kind));
      }
      for (auto& item : items) target->items.push_back(std::move(item));
    }
    return OkStatus();
  }
  Status Memo(size_t index) {
    if (stack_.empty()) return Fail("PUT with an empty stack");
    if (index > kMaxMemo) return Fail("memo index too large");
    memo_[index] = stack_.back();
    return OkStatus();
  }
  Status Get(size_t index) {
    auto it = memo_.find(index);
    if (it == memo_.end())
      return Fail("memo entry " + std::to_string(index) + " missing");
    return Push(it->second);
  }
  Status Global(std::string module, std::string name) {
    ValuePtr v = Value::Make(K::kGlobal);
    v->text = module + "." + name;
    return Push(std::move(v));
  }
  Status Call(const ValuePtr& callable, const ValuePtr& args) {
    if (!callable->is(K::kGlobal)) {
      return Fail(std::string("cannot call a ") + KindName(callable->kind));
    }
    if (!args->is(K::kTuple)) return Fail("call arguments are not a tuple");
    if (callable->text == "collections.OrderedDict" ||
        callable->text == "builtins.dict" ||
        callable->text == "__builtin__.dict") {
      if (!args->items.empty()) return Fail("OrderedDict with arguments");
      return Push(Value::Make(K::kDict));
    }
    if (!hooks_.reduce) return Fail("unsupported global " + callable->text);
    auto result = hooks_.reduce(callable, args);
    if (!result.ok()) return Fail(result.status().message());
    return Push(std::move(result).value());
  }
  Status Step(bool* stop);

  const unsigned char* data_;
  size_t size_;
  const PickleHooks& hooks_;
  size_t pos_ = 0;
  size_t op_pos_ = 0;
  unsigned op_ = 0;
  std::vector<ValuePtr> stack_;
  std::vector<size_t> marks_;
  std::unordered_map<size_t, ValuePtr> memo_;
  int64_t reach_visits_ = 0;
};

StatusOr<ValuePtr> Machine::Run(size_t* consumed) {
  bool stop = false;
  while (!stop) {
    if (pos_ >= size_) {
      op_pos_ = pos_;
      return Fail("no STOP opcode before the end of data; truncated file");
    }
    MG_RETURN_IF_ERROR(Step(&stop));
  }
  if (stack_.size() != 1 || !marks_.empty()) {
    return Fail("stack not balanced at STOP; corrupt pickle");
  }
  if (consumed) *consumed = pos_;
  return stack_.back();
}

Status Machine::Step(bool* stop) {
  op_pos_ = pos_;
  op_ = data_[pos_++];
  switch (op_) {
    case 0x80:  // PROTO
      MG_RETURN_IF_ERROR(Need(1));
      if (data_[pos_] > 5) return Fail("unsupported pickle protocol");
      ++pos_;
      return OkStatus();
    case 0x95:  // FRAME (protocol 4): the length is advisory
      MG_RETURN_IF_ERROR(Need(8));
      pos_ += 8;
      return OkStatus();
    case '.':  // STOP
      *stop = true;
      return OkStatus();
    case '(':  // MARK
      marks_.push_back(stack_.size());
      return OkStatus();
    case '0': {  // POP
      MG_ASSIGN_OR_RETURN(ValuePtr unused, Pop());
      (void)unused;
      return OkStatus();
    }
    case '1': {  // POP_MARK
      MG_ASSIGN_OR_RETURN(auto unused, PopMark());
      (void)unused;
      return OkStatus();
    }
    case '2': {  // DUP
      MG_ASSIGN_OR_RETURN(ValuePtr top, Top());
      return Push(top);
    }
    case 'N':
      return Push(Value::Make(K::kNone));
    case 0x88:
    case 0x89: {  // NEWTRUE, NEWFALSE
      ValuePtr v = Value::Make(K::kBool);
      v->boolean = op_ == 0x88;
      return Push(std::move(v));
    }
    case 'K':
      MG_RETURN_IF_ERROR(Need(1));
      return PushInt(int64_t(ReadLe(1)));
    case 'M':
      MG_RETURN_IF_ERROR(Need(2));
      return PushInt(int64_t(ReadLe(2)));
    case 'J':
      MG_RETURN_IF_ERROR(Need(4));
      return PushInt(int64_t(int32_t(uint32_t(ReadLe(4)))));
    case 0x8a:    // LONG1
    case 0x8b: {  // LONG4
      const size_t len_bytes = op_ == 0x8a ? 1 : 4;
      MG_RETURN_IF_ERROR(Need(len_bytes));
      const uint64_t n = ReadLe(len_bytes);
      if (n > 8) return Fail("integer wider than 64 bits");
      MG_RETURN_IF_ERROR(Need(n));
      uint64_t raw = ReadLe(n);
      if (n > 0 && n < 8 && (raw >> (8 * n - 1)) & 1)
        raw |= ~uint64_t(0) << (8 * n);
      return PushInt(int64_t(raw));
    }
    case 'I': {  // INT (text)
      MG_ASSIGN_OR_RETURN(std::string line, ReadLine());
      if (line == "01" || line == "00") {
        ValuePtr v = Value::Make(K::kBool);
        v->boolean = line == "01";
        return Push(std::move(v));
      }
      char* end = nullptr;
      const long long i = std::strtoll(line.c_str(), &end, 10);
      if (line.empty() || *end) return Fail("bad INT literal");
      return PushInt(i);
    }
    case 'G': {  // BINFLOAT, big-endian
      MG_RETURN_IF_ERROR(Need(8));
      uint64_t bits = 0;
      for (int i = 0; i < 8; ++i) bits = (bits << 8) | data_[pos_ + i];
      pos_ += 8;
      ValuePtr v = Value::Make(K::kFloat);
      std::memcpy(&v->real, &bits, 8);
      return Push(std::move(v));
    }
    case 'X':
      return PushSizedText(K::kString, 4);
    case 0x8c:
      return PushSizedText(K::kString, 1);
    case 0x8d:
      return PushSizedText(K::kString, 8);
    case 'U':
      return PushSizedText(K::kBytes, 1);
    case 'T':
    case 'B':
      return PushSizedText(K::kBytes, 4);
    case 'C':
      return PushSizedText(K::kBytes, 1);
    case 0x8e:
      return PushSizedText(K::kBytes, 8);
    case ')':
      return PushContainer(K::kTuple, {});
    case ']':
      return PushContainer(K::kList, {});
    case '}':
      return Push(Value::Make(K::kDict));
    case 0x85:
    case 0x86:
    case 0x87: {  // TUPLE1..3
      const size_t n = op_ - 0x84;
      std::vector<ValuePtr> items(n);
      for (size_t i = n; i-- > 0;) {
        MG_ASSIGN_OR_RETURN(items[i], Pop());
      }
      return PushContainer(K::kTuple, std::move(items));
    }
    case 't':
    case 'l': {  // TUPLE, LIST
      MG_ASSIGN_OR_RETURN(auto items, PopMark());
      return PushContainer(op_ == 't' ? K::kTuple : K::kList, std::move(items));
    }
    case 'd': {  // DICT
      MG_ASSIGN_OR_RETURN(auto items, PopMark());
      ValuePtr dict = Value::Make(K::kDict);
      MG_RETURN_IF_ERROR(AddToContainer(dict, std::move(items), true));
      return Push(std::move(dict));
    }
    case 'a': {  // APPEND
      MG_ASSIGN_OR_RETURN(ValuePtr item, Pop());
      MG_ASSIGN_OR_RETURN(ValuePtr list, Top());
      return AddToContainer(list, {item}, false);
    }
    case 'e':
    case 'u': {  // APPENDS, SETITEMS
      MG_ASSIGN_OR_RETURN(auto items, PopMark());
      MG_ASSIGN_OR_RETURN(ValuePtr target, Top());
      return AddToContainer(target, std::move(items), op_ == 'u');
    }
    case 's': {  // SETITEM
      MG_ASSIGN_OR_RETURN(ValuePtr value, Pop());
      MG_ASSIGN_OR_RETURN(ValuePtr key, Pop());
      MG_ASSIGN_OR_RETURN(ValuePtr dict, Top());
      return AddToContainer(dict, {key, value}, true);
    }
    case 'q':
      MG_RETURN_IF_ERROR(Need(1));
      return Memo(ReadLe(1));
    case 'r':
      MG_RETURN_IF_ERROR(Need(4));
      return Memo(ReadLe(4));
    case 0x94:  // MEMOIZE
      return Memo(memo_.size());
    case 'p': {  // PUT (text)
      MG_ASSIGN_OR_RETURN(std::string line, ReadLine());
      return Memo(std::strtoull(line.c_str(), nullptr, 10));
    }
    case 'h':
      MG_RETURN_IF_ERROR(Need(1));
      return Get(ReadLe(1));
    case 'j':
      MG_RETURN_IF_ERROR(Need(4));
      return Get(ReadLe(4));
    case 'g': {  // GET (text)
      MG_ASSIGN_OR_RETURN(std::string line, ReadLine());
      return Get(std::strtoull(line.c_str(), nullptr, 10));
    }
    case 'c': {  // GLOBAL
      MG_ASSIGN_OR_RETURN(std::string module, ReadLine());
      MG_ASSIGN_OR_RETURN(std::string name, ReadLine());
      return Global(std::move(module), std::move(name));
    }
    case 0x93: {  // STACK_GLOBAL
      MG_ASSIGN_OR_RETURN(ValuePtr name, Pop());
      MG_ASSIGN_OR_RETURN(ValuePtr module, Pop());
      if (!name->is(K::kString) || !module->is(K::kString)) {
        return Fail("STACK_GLOBAL needs two strings");
      }
      return Global(module->text, name->text);
    }
    case 'R':
    case 0x81: {  // REDUCE, NEWOBJ
      MG_ASSIGN_OR_RETURN(ValuePtr args, Pop());
      MG_ASSIGN_OR_RETURN(ValuePtr callable, Pop());
      return Call(callable, args);
    }
    case 'b': {  // BUILD: only attribute state of dicts/tensors, ignored
      MG_ASSIGN_OR_RETURN(ValuePtr state, Pop());
      MG_ASSIGN_OR_RETURN(ValuePtr target, Top());
      if (!target->is(K::kDict) && !target->is(K::kTensor)) {
        return Fail(std::string("BUILD on a ") + KindName(target->kind));
      }
      return OkStatus();
    }
    case 'Q': {  // BINPERSID
      MG_ASSIGN_OR_RETURN(ValuePtr pid, Pop());
      if (!hooks_.persistent_load)
        return Fail("persistent id without a loader");
      auto storage = hooks_.persistent_load(pid);
      if (!storage.ok()) return Fail(storage.status().message());
      return Push(std::move(storage).value());
    }
    default:
      return Fail("unsupported pickle opcode");
  }
}

}  // namespace

StatusOr<ValuePtr> RunPickle(const char* data, size_t size,
                             const PickleHooks& hooks, size_t* consumed) {
  Machine machine(data, size, hooks);
  return machine.Run(consumed);
}

}  // namespace mg::torch_file
