// Progress of a long command on stderr, one shape for every command: on a
// terminal one line redrawn in place (at most every 150 ms), otherwise a line
// per tenth of the work, so a log shows it too.  Nothing when quiet.
//
//   cli::Progress bar("import", "files", quiet);
//   for (...) bar(done, total);        // the last call (done == total) ends the line
//
//   import [##########....................] 120/360 files  40 files/s  eta 6s
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace sgdb::cli {

class Progress {
 public:
  Progress(std::string what, std::string unit, bool quiet = false);
  void operator()(std::int64_t done, std::int64_t total);

 private:
  std::string what_, unit_;
  bool quiet_, tty_;
  int decile_ = -1;
  std::chrono::steady_clock::time_point start_, drawn_{};
};

}  // namespace sgdb::cli
