#include "bench/mgbench/flags.h"

#include <cstdlib>

namespace mg::bench {

StatusOr<Flags> Flags::Parse(int argc, char** argv,
                             const std::set<std::string>& switches,
                             const std::set<std::string>& options) {
  Flags f;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg.rfind("--", 0) != 0)
      return InvalidArgumentError("unexpected argument '" + arg + "'");
    std::string name = arg.substr(2), value;
    const size_t eq = name.find('=');
    if (eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    if (switches.count(name)) {
      if (eq != std::string::npos)
        return InvalidArgumentError("--" + name + " takes no value");
      f.values_[name] = "1";
    } else if (options.count(name)) {
      if (eq == std::string::npos) {
        if (i + 1 >= argc)
          return InvalidArgumentError("--" + name + " needs a value");
        value = argv[++i];
      }
      f.values_[name] = value;
    } else {
      return InvalidArgumentError("unknown flag --" + name + " (see --help)");
    }
  }
  return f;
}

std::string Flags::Get(const std::string& name,
                       const std::string& fallback) const {
  auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

StatusOr<double> Flags::GetDouble(const std::string& name,
                                  double fallback) const {
  auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  if (end == it->second.c_str() || *end != '\0')
    return InvalidArgumentError("--" + name + ": '" + it->second +
                                "' is not a number");
  return v;
}

StatusOr<int> Flags::GetInt(const std::string& name, int fallback) const {
  auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  char* end = nullptr;
  const long v = std::strtol(it->second.c_str(), &end, 10);
  if (end == it->second.c_str() || *end != '\0')
    return InvalidArgumentError("--" + name + ": '" + it->second +
                                "' is not an integer");
  return static_cast<int>(v);
}

}  // namespace mg::bench
