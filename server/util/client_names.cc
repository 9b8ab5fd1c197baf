#include "server/util/client_names.h"

namespace mg::server {

namespace {

void ReplaceAll(std::string* text, const std::string& from,
                const std::string& to) {
  for (size_t at = text->find(from); at != std::string::npos;
       at = text->find(from, at + to.size())) {
    text->replace(at, from.size(), to);
  }
}

}  // namespace

Status WithClientNames(const Status& status, const std::string& dir) {
  if (status.ok() || dir.empty()) return status;
  std::string message = status.message();
  ReplaceAll(&message, dir + "/", "");
  ReplaceAll(&message, dir, "(upload)");
  return Status(status.code(), message);
}

}  // namespace mg::server
