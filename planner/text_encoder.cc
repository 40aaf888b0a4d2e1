#include "planner/text_encoder.h"

#include <cmath>
#include <cstdio>
#include <cstring>

#include "engine/error.h"
#include "planner/encoder_internal.h"

namespace sgdb::planner {
namespace {

using engine::Code;
using engine::Error;

bool isAsciiAlnum(unsigned char c) {
  return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
}
bool isDigit(unsigned char c) { return c >= '0' && c <= '9'; }
bool isSpaceOrControl(unsigned char c) { return c <= 0x20 || c == 0x7f; }

// Length of a UTF-8 lead byte's sequence (1 for ASCII and for stray continuation bytes).
std::size_t utf8Length(unsigned char c) {
  if (c >= 0xf0 && c < 0xf8) return 4;
  if (c >= 0xe0) return 3;
  if (c >= 0xc0) return 2;
  return 1;
}

// What a character starting at s[i] is, for the tokenizer.
enum class Kind { kSpace, kWord, kPunct };

// The code point of the 3-byte UTF-8 sequence at s[i] if it lies in U+2000..U+206F (General
// Punctuation), else 0.
unsigned generalPunctuation(std::string_view s, std::size_t i) {
  if (i + 2 >= s.size()) return 0;
  auto b0 = static_cast<unsigned char>(s[i]), b1 = static_cast<unsigned char>(s[i + 1]),
       b2 = static_cast<unsigned char>(s[i + 2]);
  if (b0 != 0xe2 || (b1 != 0x80 && b1 != 0x81) || (b2 & 0xc0) != 0x80) return 0;
  unsigned cp = 0x2000 + ((b1 - 0x80) << 6) + (b2 - 0x80);
  return cp <= 0x206f ? cp : 0;
}

// Replaces typographic quotes by ASCII ones and U+00A0 / U+2000..U+200B by spaces.
std::string normalise(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    auto c = static_cast<unsigned char>(text[i]);
    if (c == 0xc2 && i + 1 < text.size() && static_cast<unsigned char>(text[i + 1]) == 0xa0) {
      out += ' ';
      i += 2;
      continue;
    }
    if (unsigned cp = generalPunctuation(text, i)) {
      if (cp == 0x2018 || cp == 0x2019 || cp == 0x201b || cp == 0x2032)
        out += '\'';
      else if (cp == 0x201c || cp == 0x201d || cp == 0x201f || cp == 0x2033)
        out += '"';
      else if (cp <= 0x200b)
        out += ' ';
      else
        out.append(text.substr(i, 3));
      i += 3;
      continue;
    }
    out += static_cast<char>(c);
    ++i;
  }
  return out;
}

Kind kindAt(std::string_view s, std::size_t i) {
  auto c = static_cast<unsigned char>(s[i]);
  if (isSpaceOrControl(c)) return Kind::kSpace;
  if (isAsciiAlnum(c)) return Kind::kWord;
  if (c < 0x80) return Kind::kPunct;
  return generalPunctuation(s, i) ? Kind::kPunct : Kind::kWord;
}

void lowerAscii(std::string& w) {
  for (char& ch : w)
    if (ch >= 'A' && ch <= 'Z') ch = static_cast<char>(ch - 'A' + 'a');
}

bool endsWith(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

void splitClitics(std::string word, std::vector<std::string>& out) {
  if (word.size() > 3 && endsWith(word, "n't")) {
    out.push_back(word.substr(0, word.size() - 3));
    out.emplace_back("n't");
    return;
  }
  auto p = word.rfind('\'');
  if (p != std::string::npos && p > 0) {
    std::string_view suffix = std::string_view(word).substr(p);
    if (suffix == "'s" || suffix == "'re" || suffix == "'ve" || suffix == "'ll" || suffix == "'m" ||
        suffix == "'d") {
      std::string clitic(suffix);
      word.resize(p);
      out.push_back(std::move(word));
      out.push_back(std::move(clitic));
      return;
    }
  }
  out.push_back(std::move(word));
}

}  // namespace

std::vector<std::string> tokenize(std::string_view text) {
  const std::string s = normalise(text);
  const std::size_t n = s.size();
  std::vector<std::string> out;
  auto wordAt = [&](std::size_t k) { return k < n && kindAt(s, k) == Kind::kWord; };
  for (std::size_t i = 0; i < n;) {
    Kind k = kindAt(s, i);
    if (k == Kind::kSpace) {
      ++i;
      continue;
    }
    if (k == Kind::kPunct) {
      std::size_t len = static_cast<unsigned char>(s[i]) < 0x80 ? 1 : 3;
      out.push_back(s.substr(i, len));
      i += len;
      continue;
    }
    std::size_t j = i;
    while (j < n) {
      auto c = static_cast<unsigned char>(s[j]);
      if (wordAt(j)) {
        j += std::min(utf8Length(c), n - j);
      } else if ((c == '-' || c == '\'') && j > i && wordAt(j + 1)) {
        ++j;  // the previous character is part of the word, so it is a word character
      } else if ((c == '.' || c == ',') && j > i && isDigit(static_cast<unsigned char>(s[j - 1])) &&
                 j + 1 < n && isDigit(static_cast<unsigned char>(s[j + 1]))) {
        ++j;
      } else {
        break;
      }
    }
    std::string word = s.substr(i, j - i);
    lowerAscii(word);
    splitClitics(std::move(word), out);
    i = j;
  }
  return out;
}

bool isPunctuation(std::string_view token) {
  if (token.empty()) return false;
  if (token.size() == 3 && generalPunctuation(token, 0)) return true;
  for (unsigned char c : token)
    if (c >= 0x80 || isAsciiAlnum(c) || isSpaceOrControl(c)) return false;
  return true;
}

std::uint64_t textHash(std::string_view text) { return internal::fnv1a64(text); }

namespace internal {

std::vector<float> sentenceMean(const std::vector<std::string>& tokens,
                                const std::vector<float>& words, int dim, bool normalise) {
  std::vector<float> mean(static_cast<std::size_t>(dim), 0.0f);
  bool any_word = false;
  for (const auto& t : tokens) any_word = any_word || !isPunctuation(t);
  std::vector<double> acc(mean.size(), 0.0);
  std::size_t used = 0;
  for (std::size_t r = 0; r < tokens.size(); ++r) {
    if (any_word && isPunctuation(tokens[r])) continue;
    const float* row = words.data() + r * static_cast<std::size_t>(dim);
    for (int d = 0; d < dim; ++d) acc[d] += row[d];
    ++used;
  }
  if (used == 0) return mean;
  double norm2 = 0;
  for (int d = 0; d < dim; ++d) {
    acc[d] /= static_cast<double>(used);
    norm2 += acc[d] * acc[d];
  }
  double scale = 1.0;
  if (normalise) scale = norm2 > 0 ? 1.0 / std::sqrt(norm2) : 0.0;
  for (int d = 0; d < dim; ++d) mean[d] = static_cast<float>(acc[d] * scale);
  return mean;
}

std::uint64_t fnv1a64Words(const unsigned char* p, std::uint64_t n, std::uint64_t h) {
  std::uint64_t i = 0;
  for (; i + 8 <= n; i += 8) {
    std::uint64_t w;
    std::memcpy(&w, p + i, 8);  // little-endian hosts only (static_assert in glove.cc)
    h ^= w;
    h *= kFnvPrime;
  }
  for (; i < n; ++i) {
    h ^= p[i];
    h *= kFnvPrime;
  }
  return h;
}

std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

}  // namespace internal

}  // namespace sgdb::planner
