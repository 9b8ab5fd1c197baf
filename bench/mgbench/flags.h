// A minimal --flag [value] parser: mgbench also builds engine-only, where
// CLI11 is not required.
#pragma once

#include <map>
#include <set>
#include <string>

#include "core/engine/status.h"

namespace mg::bench {

class Flags {
 public:
  // `switches` take no value, `options` take one; anything else is an error.
  static StatusOr<Flags> Parse(int argc, char** argv,
                               const std::set<std::string>& switches,
                               const std::set<std::string>& options);

  bool Has(const std::string& name) const { return values_.count(name) > 0; }
  std::string Get(const std::string& name, const std::string& fallback) const;
  StatusOr<double> GetDouble(const std::string& name, double fallback) const;
  StatusOr<int> GetInt(const std::string& name, int fallback) const;

 private:
  std::map<std::string, std::string> values_;
};

}  // namespace mg::bench
