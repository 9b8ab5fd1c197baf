#include "server/api/auth.h"

#include <fstream>
#include <sstream>

namespace mg::server {

StatusOr<TokenAuth> TokenAuth::FromFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return InvalidArgumentError("cannot read tokens file " + path);
  TokenAuth auth;
  auth.enabled_ = true;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    std::istringstream fields(line);
    std::string token, tenant, extra;
    if (!(fields >> token) || token[0] == '#') continue;  // blank or comment
    if (!(fields >> tenant) || (fields >> extra)) {
      return InvalidArgumentError(path + ":" + std::to_string(lineno) +
                                  ": expected `TOKEN TENANT`");
    }
    if (!auth.tenants_.emplace(token, tenant).second) {
      return InvalidArgumentError(path + ":" + std::to_string(lineno) +
                                  ": token listed twice");
    }
  }
  if (auth.tenants_.empty()) {
    return InvalidArgumentError("tokens file " + path + " has no tokens");
  }
  return auth;
}

StatusOr<std::string> TokenAuth::Authenticate(
    const grpc::ServerContext& ctx) const {
  if (!enabled_) return std::string("default");
  auto range = ctx.client_metadata().equal_range("authorization");
  if (range.first == range.second) {
    return Status(StatusCode::kUnauthenticated,
                  "missing `authorization: Bearer TOKEN` metadata (mgclient "
                  "--token or MG_TOKEN)");
  }
  std::string value(range.first->second.data(), range.first->second.size());
  const std::string prefix = "Bearer ";
  if (value.compare(0, prefix.size(), prefix) != 0) {
    return Status(StatusCode::kUnauthenticated,
                  "authorization metadata must be `Bearer TOKEN`");
  }
  auto it = tenants_.find(value.substr(prefix.size()));
  if (it == tenants_.end()) {
    return Status(StatusCode::kUnauthenticated, "unknown token");
  }
  return it->second;
}

}  // namespace mg::server
