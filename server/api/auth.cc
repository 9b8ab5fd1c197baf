#include "server/api/auth.h"

#include <openssl/crypto.h>
#include <openssl/sha.h>

#include <fstream>
#include <sstream>

namespace mg::server {

namespace {

std::string Digest(const std::string& token) {
  unsigned char out[SHA256_DIGEST_LENGTH];
  SHA256(reinterpret_cast<const unsigned char*>(token.data()), token.size(),
         out);
  return std::string(reinterpret_cast<const char*>(out), sizeof(out));
}

}  // namespace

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
    const std::string digest = Digest(token);
    for (const Token& t : auth.tokens_) {
      if (t.digest == digest) {
        return InvalidArgumentError(path + ":" + std::to_string(lineno) +
                                    ": token listed twice");
      }
    }
    auth.tokens_.push_back({digest, tenant});
  }
  if (auth.tokens_.empty()) {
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
  std::string tenant = TenantOf(value.substr(prefix.size()));
  if (tenant.empty()) {
    return Status(StatusCode::kUnauthenticated, "unknown token");
  }
  return tenant;
}

std::string TokenAuth::TenantOf(const std::string& token) const {
  const std::string digest = Digest(token);
  const Token* match = nullptr;
  for (const Token& t : tokens_) {
    // Digests, not tokens: equal lengths, and no prefix of a real token
    // compares longer than any other.
    if (CRYPTO_memcmp(t.digest.data(), digest.data(), digest.size()) == 0) {
      match = &t;
    }
  }
  return match ? match->tenant : std::string();
}

}  // namespace mg::server
