// Error messages as a client may read them: the files it sent are named
// as it named them, never by where the server keeps them (a staging or
// job folder under --data tells a client the server's layout).
#pragma once

#include <string>

#include "core/engine/status.h"

namespace mg::server {

// `status` with every "DIR/" removed and any other mention of `dir`
// replaced by "(upload)"; OK stays OK.
Status WithClientNames(const Status& status, const std::string& dir);

}  // namespace mg::server
