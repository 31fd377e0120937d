// The `epinet` command line: flag parsing only; every subcommand calls the library.
#pragma once

namespace epinet {

// Exit status of every subcommand (README, "Exit status").
constexpr int kExitSuccess = 0;
constexpr int kExitFailure = 1;    // an unexpected failure at run time (`epinet: failed: …`)
constexpr int kExitBadInput = 2;   // bad input: one line `epinet: error: …`, nothing written
// The work ran and its outputs are written, but the run did not succeed: `learn` ended other
// than converged or failed its task check; `sweep --fail-on-failed-run` had such a run. One line
// on stderr says which, also with --quiet.
constexpr int kExitRunFailed = 3;

int RunCli(int argc, char** argv);

}  // namespace epinet
