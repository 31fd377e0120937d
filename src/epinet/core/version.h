// The version of epinet and the source it was built from, recorded in every result.json and
// manifest.json (provenance).
#pragma once

#include <string>

namespace epinet {

// "MAJOR.MINOR.PATCH", the same as `epinet --version`.
std::string version();
// The git commit the build was made from ("abc1234", with "-dirty" for uncommitted changes),
// or "unknown" outside a git checkout.
std::string git_commit();

}  // namespace epinet
