// Test helper: the resolved settings of a Config (or resolved settings as they are), so a test
// can build its case as a Config and hand either form to the code under test.
#pragma once

#include "epinet/plants/resolve.h"
#include "epinet/setup/config_keys.h"
#include "epinet/setup/settings.h"

namespace epinet::testing {

inline Settings Resolved(const Config& c) { return Resolve(c); }
inline const Settings& Resolved(const Settings& s) { return s; }

}  // namespace epinet::testing
