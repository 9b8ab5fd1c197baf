#include "client/flag_values.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

namespace mg::client {

namespace {

constexpr char kSpace[] = " \t\r\n";

bool ParseResolution(const std::string& text, int* value) {
  if (text.empty() || text.size() > 6 ||
      text.find_first_not_of("0123456789") != std::string::npos) {
    return false;
  }
  *value = std::stoi(text);
  return true;
}

}  // namespace

bool ParseResolutionList(const std::vector<std::string>& words,
                         std::vector<int>* resolutions, std::string* error) {
  resolutions->clear();
  for (const std::string& word : words) {
    std::istringstream parts(word);
    std::string part;
    int value = 0;
    while (std::getline(parts, part, ',')) {
      if (!ParseResolution(part, &value)) {
        *error = "'" + word +
                 "' is not a list of resolutions (whole numbers, e.g. "
                 "512,1024; 0 for none)";
        return false;
      }
      resolutions->push_back(value);
    }
  }
  return true;
}

bool ReadTokenFile(const std::string& path, std::string* token,
                   std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = "cannot read " + path + ": " + std::strerror(errno);
    return false;
  }
  std::string line;
  std::getline(in, line);
  const size_t begin = line.find_first_not_of(kSpace);
  if (begin == std::string::npos) {
    *error = path + " holds no token (its first line is empty)";
    return false;
  }
  *token = line.substr(begin, line.find_last_not_of(kSpace) - begin + 1);
  return true;
}

}  // namespace mg::client
