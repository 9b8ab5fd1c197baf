// `mgclient info [--json]`: what the server runs and the limits a
// submission must respect (GetServerInfo).
#pragma once

#include "client/connection.h"

namespace mg::client {

int Info(const Connection& c, bool json);

}  // namespace mg::client
