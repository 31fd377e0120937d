// The `epinet` command line: flag parsing only; every subcommand calls the library.
#pragma once

namespace epinet {

// Exit status: 0 success, 2 bad input (one-line message on stderr, nothing written),
// 1 an unexpected runtime failure.
int RunCli(int argc, char** argv);

}  // namespace epinet
