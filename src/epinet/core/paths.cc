#include "epinet/core/paths.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <system_error>

#include "epinet/core/build_info.h"
#include "epinet/core/error.h"

namespace epinet {
namespace {

namespace fs = std::filesystem;

// The file this code was loaded from: the executable, or the shared module (Python) it is in.
fs::path ThisBinary() {
  Dl_info info{};
  if (::dladdr(reinterpret_cast<void*>(&ThisBinary), &info) && info.dli_fname && info.dli_fname[0] == '/')
    return fs::path(info.dli_fname);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe;
}

bool HasModels(const fs::path& dir) {
  std::error_code ec;
  return fs::is_directory(dir / "models", ec);
}

}  // namespace

std::string DataDir() {
  if (const char* env = std::getenv("EPINET_DATA_DIR"); env && *env) {
    if (!HasModels(env)) throw ConfigError(std::string("EPINET_DATA_DIR=") + env + " has no models/ directory");
    return env;
  }
  static const std::string found = [] {
    const fs::path bin = ThisBinary();
    if (bin.empty()) return std::string();
    fs::path base = bin.parent_path();
    for (int up = 0; up <= 4; ++up) {
      const fs::path candidate = base / "share" / "epinet";
      if (HasModels(candidate)) return fs::weakly_canonical(candidate).string();
      base = base.parent_path();
    }
    return std::string();
  }();
  if (found.empty())
    throw ConfigError("cannot find epinet's data directory (share/epinet beside the program); set EPINET_DATA_DIR");
  return found;
}

std::string ModelFile(const std::string& name) { return DataDir() + "/models/" + name; }
std::string ScriptFile(const std::string& name) { return DataDir() + "/scripts/" + name; }

std::string PythonInterpreter() {
  if (const char* env = std::getenv("EPINET_PYTHON"); env && *env) return env;
  return kConfiguredPython;
}

}  // namespace epinet
