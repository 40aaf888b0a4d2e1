// The pattern every fuzz target follows (one file per target: fuzz_<name>.cc):
//
//   #include "tests/fuzz/fuzz_util.h"
//   static void seeds(sgdb::fuzz::Seeds& s) { s.add("tiny", "..."); s.link(shared_file); }
//   SGDB_FUZZ_SEEDS(seeds)
//   extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
//     sgdb::fuzz::guard([&] { ... call the code under test ... });
//     return 0;
//   }
//
// guard() lets sgdb::engine::Error through as "rejected input" (optionally
// checking its code) and turns anything else -- another exception type, an
// Error with a code that means a bug -- into an abort that libFuzzer reports.
//
// Seeds are not checked in: the target writes them at run time
// (SGDB_FUZZ_WRITE_SEEDS=DIR runs the seed function and exits), from the tiny
// fixtures and, when the shared GRID scene is present, from its files
// (symlinked by path, never copied into the repository).
//
// Without -DSGDB_FUZZ=ON the same file links fuzz_replay.cc instead of
// libFuzzer: a plain program that runs every seed, a few thousand
// deterministic mutations of them and any files named on its command line
// (tests/fuzz/regressions/<name>/), so gcc and ASan builds run each target too.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "engine/error.h"

namespace sgdb::fuzz {

namespace fs = std::filesystem;

// The shared GRID scene directory ($SGDB_GRID_MINI, else the CMake default), or empty.
inline fs::path gridMini() {
  const char* env = std::getenv("SGDB_GRID_MINI");
  fs::path p = env && *env ? fs::path(env) : fs::path(SGDB_GRID_MINI);
  std::error_code ec;
  return fs::is_directory(p, ec) ? p : fs::path();
}

class Seeds {
 public:
  // A seed given as bytes.
  void add(std::string name, std::string bytes) {
    items_.push_back({std::move(name), std::move(bytes), {}});
  }
  // A seed that is an existing file (the shared scene, the repo's examples):
  // written as a symlink to it.  Missing files are skipped.
  void link(const fs::path& file) {
    std::error_code ec;
    if (fs::is_regular_file(file, ec)) items_.push_back({file.filename().string(), {}, file});
  }

  struct Item {
    std::string name;
    std::string bytes;
    fs::path file;  // non-empty: a link to this file
  };
  const std::vector<Item>& items() const { return items_; }

 private:
  std::vector<Item> items_;
};

using SeedFn = void (*)(Seeds&);

// Set by SGDB_FUZZ_SEEDS; read by fuzz_replay.cc.
inline SeedFn& seedFunction() {
  static SeedFn fn = nullptr;
  return fn;
}
struct SeedRegistrar {
  explicit SeedRegistrar(SeedFn fn) { seedFunction() = fn; }
};

// Writes the seeds into `dir` (created if needed).
inline void writeSeeds(SeedFn fn, const fs::path& dir) {
  Seeds s;
  fn(s);
  fs::create_directories(dir);
  int i = 0;
  for (const auto& it : s.items()) {
    fs::path p = dir / (std::to_string(i++) + "-" + it.name);
    std::error_code ec;
    fs::remove(p, ec);
    if (!it.file.empty()) {
      fs::create_symlink(fs::absolute(it.file), p);
    } else {
      std::FILE* f = std::fopen(p.c_str(), "wb");
      if (!f) {
        std::perror(p.c_str());
        std::exit(1);
      }
      std::fwrite(it.bytes.data(), 1, it.bytes.size(), f);
      std::fclose(f);
    }
  }
  std::printf("wrote %zu seeds to %s\n", s.items().size(), dir.c_str());
}

[[noreturn]] inline void bug(const std::string& what) {
  std::fprintf(stderr, "sgdb fuzz: BUG: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

// Runs f; an engine::Error whose code is in `allowed` is a rejected input
// (fine); anything else thrown is a bug.  Returns true when f returned.
template <class F>
bool guard(F&& f, std::initializer_list<engine::Code> allowed = {engine::Code::kBadInput}) {
  try {
    f();
    return true;
  } catch (const engine::Error& e) {
    for (auto c : allowed)
      if (e.code() == c) return false;
    bug("unexpected Error(" + std::string(engine::codeName(e.code())) + "): " + e.what());
  } catch (const std::exception& e) {
    bug(std::string("non-sgdb exception escaped: ") + e.what());
  }
}

// Checks an invariant of the code under test.
inline void require(bool ok, const std::string& what) {
  if (!ok) bug(what);
}

}  // namespace sgdb::fuzz

#ifdef SGDB_FUZZ_LIBFUZZER
#define SGDB_FUZZ_SEEDS(fn)                                                    \
  static ::sgdb::fuzz::SeedRegistrar sgdb_fuzz_seed_registrar(fn);             \
  extern "C" int LLVMFuzzerInitialize(int*, char***) {                         \
    if (const char* dir = std::getenv("SGDB_FUZZ_WRITE_SEEDS"); dir && *dir) { \
      ::sgdb::fuzz::writeSeeds(fn, dir);                                       \
      std::exit(0);                                                            \
    }                                                                          \
    return 0;                                                                  \
  }
#else
#define SGDB_FUZZ_SEEDS(fn) static ::sgdb::fuzz::SeedRegistrar sgdb_fuzz_seed_registrar(fn);
#endif
