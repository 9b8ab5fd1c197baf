// The idempotency key mgclient submits with when the user gives none.
#pragma once

#include <string>

namespace mg::client {

// "mgclient-" and 128 random bits in hex: unique per submission.
std::string NewIdempotencyKey();

}  // namespace mg::client
