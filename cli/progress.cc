#include "cli/progress.h"

#include <unistd.h>

#include <cstdio>

#include <fmt/format.h>

namespace sgdb::cli {

Progress::Progress(std::string what, std::string unit, bool quiet)
    : what_(std::move(what)),
      unit_(std::move(unit)),
      quiet_(quiet),
      tty_(::isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()) {}

void Progress::operator()(std::int64_t done, std::int64_t total) {
  if (quiet_ || total <= 0) return;
  const auto now = std::chrono::steady_clock::now();
  const bool last = done >= total;
  if (tty_) {
    if (!last && now - drawn_ < std::chrono::milliseconds(150)) return;
    drawn_ = now;
  } else {
    const int decile = static_cast<int>(10 * done / total);
    if (!last && decile == decile_) return;
    decile_ = decile;
  }
  const double secs = std::chrono::duration<double>(now - start_).count();
  const int width = 30;
  const int fill = static_cast<int>(width * std::min(done, total) / total);
  const double rate = secs > 0 ? static_cast<double>(done) / secs : 0;
  const double eta = rate > 0 ? static_cast<double>(total - done) / rate : 0;
  fmt::print(stderr, "{}{} [{}{}] {}/{} {}  {:.0f} {}/s  {} {:.0f}s{}", tty_ ? "\r" : "", what_,
             std::string(fill, '#'), std::string(width - fill, '.'), done, total, unit_, rate,
             unit_, last ? "took" : "eta", last ? secs : eta, tty_ && !last ? "" : "\n");
  std::fflush(stderr);
}

}  // namespace sgdb::cli
