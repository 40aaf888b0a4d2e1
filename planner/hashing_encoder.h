// Internal to planner/: not installed (public headers: cmake/SgdbInstall.cmake).
// The "hashing" text encoder: deterministic vectors from hashed character n-grams, no download
// (torch-free header).
//
// Word vector of a token t: every byte n-gram (n = 3, 4, 5) of "<" t ">" plus the whole
// token is hashed with FNV-1a 64 (then the murmur3 64-bit finaliser); the hash picks a bucket
// (h mod dim) and a sign (top bit), the signed counts are summed and the result is
// L2-normalised.  Sentence = L2-normalised mean of the word vectors of the non-punctuation
// tokens (of all tokens if there are no others; zeros for an empty text).  The floats depend on
// nothing but the token bytes and dim, so they are the same on every machine.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "planner/text_encoder.h"

namespace sgdb::planner {

// Writes the unit-length hashed vector of one token into out[0 .. dim).
// REQUIRES: dim >= 1, out has room for dim floats.
void hashedWordVector(std::string_view token, int dim, float* out);

class HashingEncoder final : public TextEncoder {
 public:
  // Throws engine::Error(kInvalidArgument) unless 1 <= dim <= 65536.
  explicit HashingEncoder(int dim = 100);

  std::string id() const override;  // "hashing-v1-<dim>"
  int dim() const override { return dim_; }
  TextEncoding encode(std::string_view text) const override;
  std::vector<float> encodeSentence(std::string_view text) const override;

 private:
  int dim_;
};

}  // namespace sgdb::planner
