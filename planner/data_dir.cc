#include "planner/data_dir.h"

#include <dlfcn.h>

#include <cstdlib>
#include <system_error>

namespace sgdb::planner {

namespace fs = std::filesystem;

namespace {

// <prefix>/share/sgdb of the install that holds this library, or "" when this
// library is not in an install (or the directory is missing).
fs::path installedDataDir() {
  Dl_info info{};
  if (::dladdr(reinterpret_cast<void*>(&installedDataDir), &info) == 0 || !info.dli_fname)
    return {};
  std::error_code ec;
  const fs::path lib = fs::canonical(info.dli_fname, ec);
  if (ec) return {};
  const fs::path dir = (lib.parent_path() / SGDB_DATA_FROM_LIBDIR).lexically_normal();
  return fs::is_directory(dir, ec) ? dir : fs::path{};
}

}  // namespace

DataFiles dataFiles() {
  DataFiles f;
  fs::path root;
  if (const char* env = std::getenv("SGDB_DATA_DIR"); env && *env) {
    root = env;
  } else {
    root = installedDataDir();
  }
  if (!root.empty()) {
    f.models = root / "models";
    f.glove = root / "glove-100d.sgv";
  } else {
    f.models = SGDB_BUILD_MODELS_DIR;
    f.glove = fs::path(SGDB_BUILD_DATA_DIR) / "glove-100d.sgv";
  }
  if (const char* g = std::getenv("SGDB_GLOVE"); g && *g) f.glove = g;
  return f;
}

}  // namespace sgdb::planner
