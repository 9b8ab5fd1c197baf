#include "client/idempotency_key.h"

#include <cstdio>
#include <random>

namespace mg::client {

std::string NewIdempotencyKey() {
  std::random_device device;
  std::mt19937_64 rng((static_cast<uint64_t>(device()) << 32) ^ device());
  char buf[48];
  std::snprintf(buf, sizeof(buf), "mgclient-%016llx%016llx",
                static_cast<unsigned long long>(rng()),
                static_cast<unsigned long long>(rng()));
  return buf;
}

}  // namespace mg::client
