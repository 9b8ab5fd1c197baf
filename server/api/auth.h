// Bearer-token authentication: a tokens file of `TOKEN TENANT` lines maps
// each token to the tenant whose jobs it may see and act on.
#pragma once

#include <grpcpp/server_context.h>

#include <map>
#include <string>

#include "core/engine/status.h"

namespace mg::server {

class TokenAuth {
 public:
  // No tokens file: every caller is tenant "default".
  TokenAuth() = default;
  static StatusOr<TokenAuth> FromFile(const std::string& path);

  size_t num_tokens() const { return tenants_.size(); }
  // The caller's tenant, or UNAUTHENTICATED saying what was wrong.
  StatusOr<std::string> Authenticate(const grpc::ServerContext& ctx) const;

 private:
  bool enabled_ = false;
  std::map<std::string, std::string> tenants_;  // token -> tenant
};

}  // namespace mg::server
