#include "planner/hashing_encoder.h"

#include <cmath>

#include "engine/error.h"
#include "planner/encoder_internal.h"

namespace sgdb::planner {

void hashedWordVector(std::string_view token, int dim, float* out) {
  using internal::fmix64;
  using internal::fnv1a64;
  for (int d = 0; d < dim; ++d) out[d] = 0.0f;
  const auto udim = static_cast<std::uint64_t>(dim);
  auto add = [&](std::uint64_t h) {
    h = fmix64(h);
    out[h % udim] += (h >> 63) ? -1.0f : 1.0f;
  };
  std::string padded;
  padded.reserve(token.size() + 2);
  padded += '<';
  padded += token;
  padded += '>';
  const std::string_view p(padded);
  for (std::size_t n = 3; n <= 5; ++n)
    for (std::size_t i = 0; i + n <= p.size(); ++i) add(fnv1a64(p.substr(i, n)));
  // The whole token, under its own prefix so that it differs from the n-gram "<t>".
  const std::uint64_t whole = fnv1a64(token, fnv1a64("w:"));
  add(whole);
  double norm2 = 0;
  for (int d = 0; d < dim; ++d) norm2 += static_cast<double>(out[d]) * out[d];
  if (norm2 == 0) {  // every feature cancelled out: fall back to a signed one-hot
    const std::uint64_t h = fmix64(whole ^ 0x9e3779b97f4a7c15ULL);
    out[h % udim] = (h >> 63) ? -1.0f : 1.0f;
    return;
  }
  const float inv = static_cast<float>(1.0 / std::sqrt(norm2));
  for (int d = 0; d < dim; ++d) out[d] *= inv;
}

HashingEncoder::HashingEncoder(int dim) : dim_(dim) {
  if (dim < 1 || dim > 65536)
    throw engine::Error(engine::Code::kInvalidArgument,
                        "hashing encoder: dim must be in 1..65536, got " + std::to_string(dim));
}

std::string HashingEncoder::id() const { return "hashing-v1-" + std::to_string(dim_); }

TextEncoding HashingEncoder::encode(std::string_view text) const {
  TextEncoding e;
  e.tokens = tokenize(text);
  const auto d = static_cast<std::size_t>(dim_);
  e.words.resize(e.tokens.size() * d);
  for (std::size_t r = 0; r < e.tokens.size(); ++r)
    hashedWordVector(e.tokens[r], dim_, e.words.data() + r * d);
  e.sentence = internal::sentenceMean(e.tokens, e.words, dim_, /*normalise=*/true);
  return e;
}

std::vector<float> HashingEncoder::encodeSentence(std::string_view text) const {
  return encode(text).sentence;
}

}  // namespace sgdb::planner
