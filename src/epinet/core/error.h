// Errors the command line and the Python module turn into a clean user-facing failure.
#pragma once

#include <stdexcept>

namespace epinet {

// Bad user input (config, flags, models): the message names the offending key, flag, file or
// value in one line. The command line exits with status 2 on it and writes nothing.
class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

}  // namespace epinet
