// Internal to planner/: not installed (public headers: cmake/SgdbInstall.cmake).
// Helpers shared by the text encoders' sources (torch-free).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace sgdb::planner::internal {

inline constexpr std::uint64_t kFnvOffset = 0xcbf29ce484222325ULL;
inline constexpr std::uint64_t kFnvPrime = 0x100000001b3ULL;

inline std::uint64_t fnv1a64(std::string_view s, std::uint64_t h = kFnvOffset) {
  for (unsigned char c : s) {
    h ^= c;
    h *= kFnvPrime;
  }
  return h;
}

// murmur3's 64-bit finaliser: spreads FNV's weak low bits over the whole word.
inline std::uint64_t fmix64(std::uint64_t k) {
  k ^= k >> 33;
  k *= 0xff51afd7ed558ccdULL;
  k ^= k >> 33;
  k *= 0xc4ceb9fe1a85ec53ULL;
  k ^= k >> 33;
  return k;
}

// FNV-1a 64 over the 8-byte little-endian words of p[0, n) (the n % 8 tail bytes one by one);
// continue a running hash by passing it as h.  Eight times faster than the byte-wise form.
std::uint64_t fnv1a64Words(const unsigned char* p, std::uint64_t n, std::uint64_t h = kFnvOffset);

// Mean of the rows of words (tokens.size() x dim) whose token is not punctuation (of all rows
// when every token is punctuation); zeros when there are no tokens.  Optionally L2-normalised.
std::vector<float> sentenceMean(const std::vector<std::string>& tokens,
                                const std::vector<float>& words, int dim, bool normalise);

// Lower-case hex of v, 16 digits.
std::string hex64(std::uint64_t v);

}  // namespace sgdb::planner::internal
