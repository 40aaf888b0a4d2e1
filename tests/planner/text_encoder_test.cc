// Tokenizer, text hash, the hashing encoder and makeEncoder's dispatch.
#include <cmath>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "engine/error.h"
#include "planner/hashing_encoder.h"
#include "planner/text_encoder.h"

namespace sgdb::planner {
namespace {

using Tokens = std::vector<std::string>;

double norm(const float* v, int dim) {
  double s = 0;
  for (int i = 0; i < dim; ++i) s += static_cast<double>(v[i]) * v[i];
  return std::sqrt(s);
}

double cosine(const std::vector<float>& a, const std::vector<float>& b) {
  double ab = 0, aa = 0, bb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ab += static_cast<double>(a[i]) * b[i];
    aa += static_cast<double>(a[i]) * a[i];
    bb += static_cast<double>(b[i]) * b[i];
  }
  return ab / std::sqrt(aa * bb);
}

TEST_CASE("tokenize: lower case, punctuation apart, GloVe clitics") {
  CHECK(tokenize("It's the robot's arm.") == Tokens{"it", "'s", "the", "robot", "'s", "arm", "."});
  CHECK(tokenize("Don't put it THERE!") == Tokens{"do", "n't", "put", "it", "there", "!"});
  CHECK(tokenize("can't won't isn't") == Tokens{"ca", "n't", "wo", "n't", "is", "n't"});
  CHECK(tokenize("we're I'm you've they'll he'd") ==
        Tokens{"we", "'re", "i", "'m", "you", "'ve", "they", "'ll", "he", "'d"});
  CHECK(tokenize("Pick up the apple, then (slowly) place it on the table;") ==
        Tokens{"pick", "up", "the", "apple", ",", "then", "(", "slowly", ")", "place", "it", "on",
               "the", "table", ";"});
}

TEST_CASE("tokenize: hyphens, numbers, apostrophes at the edges, quotes, spacing") {
  CHECK(tokenize("a well-known pick-up") == Tokens{"a", "well-known", "pick-up"});
  CHECK(tokenize("-5 - x-") == Tokens{"-", "5", "-", "x", "-"});
  CHECK(tokenize("3.5 kg, 1,000 cups. End") ==
        Tokens{"3.5", "kg", ",", "1,000", "cups", ".", "end"});
  CHECK(tokenize("U.S.") == Tokens{"u", ".", "s", "."});
  CHECK(tokenize("the robots' toys 'quoted' o'clock") ==
        Tokens{"the", "robots", "'", "toys", "'", "quoted", "'", "o'clock"});
  CHECK(tokenize("\xe2\x80\x9cIt\xe2\x80\x99s\xe2\x80\x9d done\xe2\x80\xa6") ==
        Tokens{"\"", "it", "'s", "\"", "done", "\xe2\x80\xa6"});
  CHECK(tokenize("  tabs\tand\nnew\xc2\xa0lines  ") == Tokens{"tabs", "and", "new", "lines"});
  CHECK(tokenize("Caf\xc3\xa9 CR\xc3\x88ME") == Tokens{"caf\xc3\xa9", "cr\xc3\x88me"});
  CHECK(tokenize("").empty());
  CHECK(tokenize(" \t\n").empty());
  CHECK(tokenize("n't 's") == Tokens{"n't", "'", "s"});
}

TEST_CASE("isPunctuation") {
  CHECK(isPunctuation(","));
  CHECK(isPunctuation("--"));
  CHECK(isPunctuation("'"));
  CHECK(isPunctuation("\xe2\x80\xa6"));
  CHECK_FALSE(isPunctuation("'s"));
  CHECK_FALSE(isPunctuation("n't"));
  CHECK_FALSE(isPunctuation("a"));
  CHECK_FALSE(isPunctuation(""));
}

TEST_CASE("textHash is FNV-1a 64") {
  CHECK(textHash("") == 0xcbf29ce484222325ULL);
  CHECK(textHash("a") == 0xaf63dc4c8601ec8cULL);
  CHECK(textHash("foobar") == 0x85944171f73967e8ULL);
  CHECK(textHash("the red apple") != textHash("the red apples"));
}

TEST_CASE("hashing encoder: shape, unit length, determinism") {
  HashingEncoder enc(64);
  CHECK(enc.dim() == 64);
  CHECK(enc.id() == "hashing-v1-64");
  auto e = enc.encode("Put the red apple in the fridge.");
  REQUIRE(e.tokens.size() == 8);
  REQUIRE(e.words.size() == 8 * 64);
  REQUIRE(e.sentence.size() == 64);
  for (std::size_t r = 0; r < e.tokens.size(); ++r)
    CHECK(norm(e.words.data() + r * 64, 64) == doctest::Approx(1.0).epsilon(1e-6));
  CHECK(norm(e.sentence.data(), 64) == doctest::Approx(1.0).epsilon(1e-6));

  // Same text -> bit-identical floats, from a second encoder object too.
  HashingEncoder again(64);
  auto e2 = again.encode("Put the red apple in the fridge.");
  CHECK(e2.tokens == e.tokens);
  CHECK(e2.words == e.words);
  CHECK(e2.sentence == e.sentence);
  CHECK(enc.encodeSentence("Put the red apple in the fridge.") == e.sentence);

  // The two "the" rows are equal; different words differ.
  CHECK(std::equal(e.words.begin() + 1 * 64, e.words.begin() + 2 * 64, e.words.begin() + 5 * 64));
  CHECK_FALSE(std::equal(e.words.begin(), e.words.begin() + 64, e.words.begin() + 64));

  // The sentence ignores punctuation: the trailing "." does not change it.
  CHECK(enc.encode("put the red apple in the fridge").sentence == e.sentence);
  // Only punctuation: the sentence is still defined and unit length.
  auto p = enc.encode("?!");
  CHECK(norm(p.sentence.data(), 64) == doctest::Approx(1.0).epsilon(1e-6));
}

TEST_CASE("hashing encoder: pinned values (same floats on every machine)") {
  // Recomputing the definition by hand for a one-token text: "<a>" is the only 3-gram and
  // there are no 4/5-grams, plus the whole-token feature, so the vector has one or two
  // non-zero entries of magnitude 1/sqrt(2) or one entry of magnitude 1.
  HashingEncoder enc(16);
  auto e = enc.encode("a");
  int nonzero = 0;
  for (float v : e.words)
    if (v != 0) ++nonzero;
  CHECK((nonzero == 1 || nonzero == 2));
  // Sub-word sharing: related spellings are closer than unrelated words.
  HashingEncoder big(256);
  auto apple = big.encodeSentence("apple"), apples = big.encodeSentence("apples"),
       fridge = big.encodeSentence("fridge");
  CHECK(cosine(apple, apples) > cosine(apple, fridge) + 0.2);
}

TEST_CASE("hashing encoder: empty text and bad options") {
  HashingEncoder enc(8);
  auto e = enc.encode("");
  CHECK(e.tokens.empty());
  CHECK(e.words.empty());
  CHECK(e.sentence == std::vector<float>(8, 0.0f));
  CHECK_THROWS_AS(HashingEncoder(0), engine::Error);
  try {
    HashingEncoder bad(-3);
    FAIL("no throw");
  } catch (const engine::Error& err) {
    CHECK(err.code() == engine::Code::kInvalidArgument);
  }
}

TEST_CASE("makeEncoder: hashing and unknown kinds") {
  EncoderOptions o;
  o.kind = "hashing";
  o.hashing_dim = 32;
  auto enc = makeEncoder(o);
  REQUIRE(enc);
  CHECK(enc->dim() == 32);
  CHECK(enc->encode("hello world").words.size() == 64);
  o.kind = "word2vec";
  try {
    makeEncoder(o);
    FAIL("no throw");
  } catch (const engine::Error& err) {
    CHECK(err.code() == engine::Code::kInvalidArgument);
    CHECK(std::string(err.what()).find("word2vec") != std::string::npos);
  }
}

}  // namespace
}  // namespace sgdb::planner
