// Where epinet finds its data (the shipped MJCF models, the plotting scripts) and the Python
// interpreter that runs the scripts. Nothing is found by a path compiled in from the source
// tree: the data directory is located relative to the running binary (or Python module), so an
// installed or moved tree works as it is.
#pragma once

#include <string>

namespace epinet {

// The data directory, in this order: $EPINET_DATA_DIR; else the first of share/epinet,
// ../share/epinet, … (up to four levels up) next to the executable or shared module this code
// is linked into that holds models/. An install puts bin/epinet beside share/epinet; the build
// tree has its own share/epinet (links to models/ and scripts/).
// @throws ConfigError if none is found (naming EPINET_DATA_DIR).
std::string DataDir();

// DataDir()/models/<name>, DataDir()/scripts/<name>.
std::string ModelFile(const std::string& name);
std::string ScriptFile(const std::string& name);

// $EPINET_PYTHON, else the Python 3 interpreter found when epinet was configured.
std::string PythonInterpreter();

}  // namespace epinet
