#include "epinet/core/version.h"

#include "epinet/core/build_info.h"
#include "epinet/core/git_commit.h"

namespace epinet {

std::string version() { return kVersion; }
std::string git_commit() { return kGitCommit; }

}  // namespace epinet
