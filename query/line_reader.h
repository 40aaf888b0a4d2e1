// Internal to query/: not installed (public headers: cmake/SgdbInstall.cmake).
// Request framing of `sgdb serve`: one request per line, each line whole up to
// a length limit.  A longer line is not kept: its bytes are skipped to its
// newline and it is reported as too long, so a client cannot make the server
// hold more than the limit.  Every byte is scanned once: the cost is linear in
// what the client sends, whatever its line lengths (the old reader searched the
// buffer from its start on every read: 100 MB in one line took 38 s of CPU).
//
//   query::LineReader in(fdReader(fd), 16 << 20);
//   std::string line;
//   while (auto got = in.next(line); got != LineReader::Got::kEnd) ...
//
// The fuzz target tests/fuzz/fuzz_serve_framing.cc checks it against a plain
// split of the same bytes, fed in chunks of every size.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <functional>
#include <string>

namespace sgdb::query {

class LineReader {
 public:
  // Reads up to n bytes into buf; returns how many, 0 at the end, < 0 on error
  // (both end the input).  read(2) semantics.
  using Read = std::function<ssize_t(char* buf, std::size_t n)>;

  LineReader(Read read, std::size_t max_line_bytes);

  enum class Got {
    kLine,     // `line` holds the next line, without its newline (a last line
               // without a newline counts)
    kTooLong,  // the next line was longer than max_line_bytes and was skipped
    kEnd,      // no more input
  };
  Got next(std::string& line);

 private:
  Read read_;
  std::size_t max_;
  std::string buf_;
  std::size_t scanned_ = 0;  // bytes of buf_ known to hold no newline
  bool skipping_ = false;    // inside an over-long line
};

// A LineReader::Read over a file descriptor (retries EINTR).
LineReader::Read fdReader(int fd);

}  // namespace sgdb::query
