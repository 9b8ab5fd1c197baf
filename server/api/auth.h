// Bearer-token authentication: a tokens file of `TOKEN TENANT` lines maps
// each token to the tenant whose jobs it may see and act on.
#pragma once

#include <grpcpp/server_context.h>

#include <string>
#include <vector>

#include "core/engine/status.h"

namespace mg::server {

class TokenAuth {
 public:
  // No tokens file: every caller is tenant "default".
  TokenAuth() = default;
  static StatusOr<TokenAuth> FromFile(const std::string& path);

  size_t num_tokens() const { return tokens_.size(); }
  bool enabled() const { return enabled_; }
  // The caller's tenant, or UNAUTHENTICATED saying what was wrong.
  StatusOr<std::string> Authenticate(const grpc::ServerContext& ctx) const;
  // The tenant of `token`, or empty. Takes as long whichever token is
  // given and whichever matches: every stored digest is compared in full.
  std::string TenantOf(const std::string& token) const;

 private:
  struct Token {
    std::string digest;  // SHA-256 of the token: every digest is 32 bytes
    std::string tenant;
  };
  bool enabled_ = false;
  std::vector<Token> tokens_;
};

}  // namespace mg::server
