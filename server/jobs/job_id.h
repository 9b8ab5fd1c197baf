// Job ids: the name of a job in every RPC, folder and store row. New ids
// are 128 random bits from the kernel's CSPRNG, as 32 lowercase hex digits;
// servers before issue 25 made 16 (64 bits of a seeded generator), and
// those jobs must stay reachable, so both lengths are well formed.
#pragma once

#include <string>

#include "core/engine/status.h"

namespace mg::server {

// A fresh id; the kernel's random source does not fail once the system
// has booted, so neither does this (it aborts the process if it ever did).
std::string NewJobId();

// INVALID_ARGUMENT, reason MALFORMED_JOB_ID, for an id this server could
// never have made (empty, wrong length or alphabet); `field` names the
// request field. The message quotes at most a short, escaped prefix.
Status CheckJobId(const std::string& id, const std::string& field = "id");

}  // namespace mg::server
