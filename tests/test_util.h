// Helpers shared by the test suites.
#pragma once

#include <unistd.h>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <doctest/doctest.h>

namespace sgdb::testing {

// The shared GRID scene: $SGDB_GRID_MINI, else the path CMake found; empty when absent.
inline std::filesystem::path gridMini() {
  const char* env = std::getenv("SGDB_GRID_MINI");
  std::filesystem::path p =
      env && *env ? std::filesystem::path(env) : std::filesystem::path(SGDB_GRID_MINI);
  std::error_code ec;
  if (std::filesystem::is_directory(p, ec)) return p;
  return {};
}

// A fresh, empty temporary directory removed at scope exit.
class TempDir {
 public:
  TempDir() {
    auto base = std::filesystem::temp_directory_path();
    for (int i = 0;; ++i) {
      path_ =
          base / ("sgdb-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter()++));
      if (std::filesystem::create_directory(path_)) break;
    }
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& s) const { return path_ / s; }

 private:
  static int& counter() {
    static int c = 0;
    return c;
  }
  std::filesystem::path path_;
};

}  // namespace sgdb::testing

// Skips the current test case with a message when the shared scene is absent.
#define SGDB_REQUIRE_GRID_MINI(var)                                                  \
  auto var = ::sgdb::testing::gridMini();                                            \
  if (var.empty()) {                                                                 \
    MESSAGE("skipped: ../shared/datasets/grid-mini not found (set SGDB_GRID_MINI)"); \
    return;                                                                          \
  }
