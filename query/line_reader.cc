#include "query/line_reader.h"

#include <unistd.h>

#include <cerrno>
#include <utility>

namespace sgdb::query {

LineReader::LineReader(Read read, std::size_t max_line_bytes)
    : read_(std::move(read)), max_(max_line_bytes) {}

LineReader::Got LineReader::next(std::string& line) {
  for (;;) {
    const std::size_t nl = buf_.find('\n', scanned_);
    if (nl != std::string::npos) {
      const bool too_long = skipping_ || nl > max_;
      if (!too_long) line.assign(buf_, 0, nl);
      buf_.erase(0, nl + 1);
      scanned_ = 0;
      skipping_ = false;
      return too_long ? Got::kTooLong : Got::kLine;
    }
    scanned_ = buf_.size();
    if (skipping_ || buf_.size() > max_) {  // keep nothing of an over-long line
      buf_.clear();
      scanned_ = 0;
      skipping_ = true;
    }
    char chunk[65536];
    const ssize_t n = read_(chunk, sizeof chunk);
    if (n <= 0) {
      if (skipping_) {
        skipping_ = false;
        return Got::kTooLong;
      }
      if (!buf_.empty()) {  // a last line without a newline
        line.swap(buf_);
        buf_.clear();
        scanned_ = 0;
        return Got::kLine;
      }
      return Got::kEnd;
    }
    buf_.append(chunk, static_cast<std::size_t>(n));
  }
}

LineReader::Read fdReader(int fd) {
  return [fd](char* buf, std::size_t n) -> ssize_t {
    for (;;) {
      const ssize_t got = ::read(fd, buf, n);
      if (got < 0 && errno == EINTR) continue;
      return got;
    }
  };
}

}  // namespace sgdb::query
