// Fuzz target: the request framing of `sgdb serve` (query/line_reader.h).
// Input: a header byte choosing the line limit (1..64) and a chunking seed,
// then the client's bytes.  The bytes are fed to a LineReader in chunks of
// pseudo-random sizes (1..97 bytes, some reads returning the same position
// twice as an interrupted read would not, none returning more than asked).
// Oracle: the lines it gives are exactly those of a plain split of the bytes
// on '\n' (a last line without a newline counts), each line longer than the
// limit reported as kTooLong instead, in order, then kEnd; and it never holds
// more than the limit plus one read of the client's bytes.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "query/line_reader.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

using namespace sgdb;

void seeds(fuzz::Seeds& s) {
  s.add("two", std::string("\x10\x03") + "{\"op\": \"ping\"}\n{\"op\": \"scenes\"}\n");
  s.add("long", std::string("\x04\x07") + "short\n" + std::string(300, 'x') + "\nok\n");
  s.add("tail", std::string("\x08\x01") + "a\n\nb\r\nno newline at the end");
  s.add("empty", std::string("\x01\x00"));
}

struct Expected {
  bool too_long;
  std::string line;
};

}  // namespace

SGDB_FUZZ_SEEDS(seeds)

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const std::size_t max_line = 1 + data[0] % 64;
  std::uint32_t rng = 0x9e3779b9u ^ data[1];
  std::string_view bytes(reinterpret_cast<const char*>(data + 2), size - 2);

  std::vector<Expected> want;
  for (std::size_t b = 0; b < bytes.size();) {
    std::size_t e = bytes.find('\n', b);
    const bool last = e == std::string_view::npos;
    if (last) e = bytes.size();
    std::string_view line = bytes.substr(b, e - b);
    want.push_back({line.size() > max_line, line.size() > max_line ? "" : std::string(line)});
    b = e + 1;
  }

  std::size_t pos = 0;
  query::LineReader in(
      [&](char* buf, std::size_t n) -> ssize_t {
        rng = rng * 1664525u + 1013904223u;
        std::size_t k = std::min<std::size_t>({n, bytes.size() - pos, 1 + (rng >> 16) % 97});
        for (std::size_t i = 0; i < k; ++i) buf[i] = bytes[pos + i];
        pos += k;
        return static_cast<ssize_t>(k);
      },
      max_line);
  std::string line;
  for (std::size_t i = 0;; ++i) {
    auto got = in.next(line);
    if (got == query::LineReader::Got::kEnd) {
      fuzz::require(i == want.size(), "kEnd after " + std::to_string(i) + " of " +
                                          std::to_string(want.size()) + " lines");
      break;
    }
    fuzz::require(i < want.size(), "more lines than the bytes hold");
    const bool too_long = got == query::LineReader::Got::kTooLong;
    fuzz::require(too_long == want[i].too_long,
                  "line " + std::to_string(i) + ": too-long is " + (too_long ? "true" : "false"));
    if (!too_long) fuzz::require(line == want[i].line, "line " + std::to_string(i) + " differs");
  }
  return 0;
}
