// The driver a fuzz target links when libFuzzer is not used (gcc, ASan
// builds): runs the target's seeds, deterministic mutations of them, and
// every file (or directory of files) named on the command line.
//
//   fuzz_grid_json [--mutations N] [FILE_OR_DIR...]
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

namespace fs = std::filesystem;

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void run(const std::string& bytes) {
  // A copy in its own allocation, so ASan sees reads past the end.
  std::vector<std::uint8_t> buf(bytes.begin(), bytes.end());
  LLVMFuzzerTestOneInput(buf.data(), buf.size());
}

// One deterministic mutation of `s`.
std::string mutate(std::string s, std::mt19937_64& rng) {
  static const char* kTokens[] = {"{",       "}",    "[",  "]", ",",     ":",
                                  "\"",      "null", "-1", "0", "1e308", "9223372036854775807",
                                  "\\u0000", "\n",   " "};
  const int rounds = 1 + static_cast<int>(rng() % 4);
  for (int r = 0; r < rounds; ++r) {
    const std::size_t pos = s.empty() ? 0 : rng() % (s.size() + 1);
    switch (rng() % 5) {
      case 0:  // truncate
        s.resize(pos);
        break;
      case 1:  // flip a byte
        if (!s.empty()) s[pos % s.size()] = static_cast<char>(rng() & 0xff);
        break;
      case 2:  // insert a token
        s.insert(pos, kTokens[rng() % (sizeof kTokens / sizeof kTokens[0])]);
        break;
      case 3: {  // delete a span
        std::size_t n = 1 + rng() % 16;
        if (pos < s.size()) s.erase(pos, n);
        break;
      }
      case 4: {  // duplicate a span
        if (s.empty()) break;
        std::size_t a = rng() % s.size(), n = 1 + rng() % 64;
        s.insert(pos, s.substr(a, n));
        break;
      }
    }
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  long mutations = 100;  // per seed
  std::vector<fs::path> inputs;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--mutations" && i + 1 < argc)
      mutations = std::stol(argv[++i]);
    else
      inputs.emplace_back(a);
  }
  auto fn = sgdb::fuzz::seedFunction();
  if (!fn) {
    std::fprintf(stderr, "no SGDB_FUZZ_SEEDS in this target\n");
    return 1;
  }
  sgdb::fuzz::Seeds seeds;
  fn(seeds);
  std::vector<std::string> corpus;
  for (const auto& it : seeds.items())
    corpus.push_back(it.file.empty() ? it.bytes : readFile(it.file));
  long runs = 0;
  std::mt19937_64 rng(20240611);
  for (const auto& s : corpus) {
    run(s);
    ++runs;
    for (long m = 0; m < mutations; ++m, ++runs) run(mutate(s, rng));
  }
  long files = 0;
  for (const auto& p : inputs) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      for (const auto& e : fs::recursive_directory_iterator(p))
        if (e.is_regular_file()) {
          run(readFile(e.path()));
          ++files;
        }
    } else if (fs::is_regular_file(p, ec)) {
      run(readFile(p));
      ++files;
    }
  }
  std::printf("%zu seeds, %ld runs, %ld regression files: no crash\n", corpus.size(), runs, files);
  return 0;
}
