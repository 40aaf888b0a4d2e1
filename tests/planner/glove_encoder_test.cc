// The GloVe cache: conversion of a small package in the wink format, lookups, the encoder's
// rules for unknown tokens, typed errors on bad files, and the real cache when it exists.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "engine/error.h"
#include "planner/glove.h"
#include "planner/hashing_encoder.h"
#include "planner/text_encoder.h"
#include "tests/test_util.h"

namespace sgdb::planner {
namespace {

namespace fs = std::filesystem;
using engine::Code;

// dim 4; arrays are [4 numbers, l2 norm, rank]; the entries are not in rank order, and one key
// uses escapes ("caf\u00e9", "\"").
const char* kPackage = R"({"precision":8,"l2NormIndex":4,"wordIndex":5,"size":9,"dimensions":4,
 "words":["the","king","queen","\"","banana","well","known","not","caf\u00e9"],
 "vectors":{
  "king":[0.5,-0.25,1.125,2,2.5,1],
  "the":[0.1,0.2,0.3,0.4,0.5477,0],
  "queen":[0.45,-0.2,1.0,1.9,2.3,2],
  "\"":[0,0,0,1e-3,0.001,3],
  "banana":[-1.5,2.25,-0.75,0.0,2.8,4],
  "well":[1,0,0,0,1,5],
  "known":[0,1,0,0,1,6],
  "not":[-0.5,0.5,-0.5,0.5,1,7],
  "caf\u00e9":[3.5e-1,-2E-2,0,1,1.06,8]
 },
 "unkVector":[0,0,0,0,0,-1]})";

void writeFile(const fs::path& p, const std::string& s) {
  std::ofstream f(p, std::ios::binary);
  f << s;
}

std::string readFile(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

std::vector<float> vec(const GloveVectors& g, std::string_view w) {
  auto i = g.find(w);
  REQUIRE(i >= 0);
  return {g.vector(i), g.vector(i) + g.dim()};
}

double cosine(const float* a, const float* b, int n) {
  double ab = 0, aa = 0, bb = 0;
  for (int i = 0; i < n; ++i) {
    ab += static_cast<double>(a[i]) * b[i];
    aa += static_cast<double>(a[i]) * a[i];
    bb += static_cast<double>(b[i]) * b[i];
  }
  return ab / std::sqrt(aa * bb);
}
double cosine(const std::vector<float>& a, const std::vector<float>& b) {
  return cosine(a.data(), b.data(), static_cast<int>(a.size()));
}
double norm(const float* v, int n) {
  double s = 0;
  for (int i = 0; i < n; ++i) s += static_cast<double>(v[i]) * v[i];
  return std::sqrt(s);
}

Code codeOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const engine::Error& e) {
    return e.code();
  }
  FAIL("no engine::Error thrown");
  return Code::kInternal;
}

struct Fixture {
  testing::TempDir dir;
  fs::path json = dir / "pkg.json";
  fs::path sgv = dir / "glove.sgv";
  Fixture() {
    writeFile(json, kPackage);
    auto rep = convertWinkJson(json.string(), sgv.string());
    REQUIRE(rep.words == 9);
    REQUIRE(rep.dim == 4);
    REQUIRE(rep.bytes == fs::file_size(sgv));
  }
};

TEST_CASE("glove: convert a wink package, then exact vectors by mmap") {
  Fixture fx;
  auto g = GloveVectors::open(fx.sgv.string(), /*verify=*/true);
  CHECK(g->size() == 9);
  CHECK(g->dim() == 4);
  CHECK(g->verify());
  // Words are stored in rank order.
  CHECK(g->word(0) == "the");
  CHECK(g->word(1) == "king");
  CHECK(g->word(3) == "\"");
  CHECK(g->word(8) == "caf\xc3\xa9");
  CHECK(vec(*g, "king") == std::vector<float>{0.5f, -0.25f, 1.125f, 2.0f});
  CHECK(vec(*g, "the") == std::vector<float>{0.1f, 0.2f, 0.3f, 0.4f});
  CHECK(vec(*g, "caf\xc3\xa9") == std::vector<float>{0.35f, -0.02f, 0.0f, 1.0f});
  CHECK(vec(*g, "\"") == std::vector<float>{0, 0, 0, 0.001f});
  CHECK(g->find("banana") == 4);
  CHECK(g->find("Banana") == -1);
  CHECK(g->find("") == -1);
  CHECK(g->find("bananas") == -1);
  CHECK(g->norm(1) == doctest::Approx(std::sqrt(0.25 + 0.0625 + 1.265625 + 4)));
  // The fallback norm is the median row norm.
  CHECK(g->fallbackNorm() == doctest::Approx(1.0).epsilon(1e-6));
  CHECK(g->id().rfind("glove-4d:", 0) == 0);
  CHECK(g->id().size() == std::string("glove-4d:").size() + 16);
}

TEST_CASE("glove: the id names the contents") {
  Fixture fx;
  std::string other = kPackage;
  other.replace(other.find("0.5,-0.25"), 3, "0.6");
  writeFile(fx.dir / "other.json", other);
  convertWinkJson((fx.dir / "other.json").string(), (fx.dir / "other.sgv").string());
  auto a = GloveVectors::open(fx.sgv.string());
  auto b = GloveVectors::open((fx.dir / "other.sgv").string());
  CHECK(a->id() != b->id());
  // Converting the same package again gives the same bytes.
  convertWinkJson(fx.json.string(), (fx.dir / "again.sgv").string());
  CHECK(readFile(fx.sgv) == readFile(fx.dir / "again.sgv"));
}

TEST_CASE("glove encoder: known words, clitics, hyphens, fallbacks, sentence mean") {
  Fixture fx;
  EncoderOptions o;
  o.kind = "glove";
  o.path = fx.sgv.string();
  auto enc = makeEncoder(o);
  REQUIRE(enc->dim() == 4);
  auto g = GloveVectors::open(fx.sgv.string());
  CHECK(enc->id().rfind(g->id(), 0) == 0);

  auto e = enc->encode("The King, well-known. Don't!");
  REQUIRE(e.tokens ==
          std::vector<std::string>{"the", "king", ",", "well-known", ".", "do", "n't", "!"});
  REQUIRE(e.words.size() == 8 * 4);
  auto row = [&](int r) {
    return std::vector<float>(e.words.begin() + r * 4, e.words.begin() + r * 4 + 4);
  };
  CHECK(row(0) == vec(*g, "the"));
  CHECK(row(1) == vec(*g, "king"));
  CHECK(row(3) == std::vector<float>{0.5f, 0.5f, 0.0f, 0.0f});  // mean of "well" and "known"
  CHECK(row(6) == vec(*g, "not"));                              // "n't" -> "not"
  // "," and "do" are unknown: hashing vectors scaled to the fallback norm, deterministic.
  std::vector<float> h(4);
  hashedWordVector("do", 4, h.data());
  for (float& x : h) x *= g->fallbackNorm();
  CHECK(row(5) == h);
  CHECK(norm(e.words.data() + 2 * 4, 4) == doctest::Approx(g->fallbackNorm()).epsilon(1e-5));
  // Sentence: mean over the, king, well-known, do, n't (punctuation left out).
  for (int d = 0; d < 4; ++d) {
    double m = (row(0)[d] + row(1)[d] + row(3)[d] + row(5)[d] + row(6)[d]) / 5.0;
    CHECK(e.sentence[d] == doctest::Approx(m).epsilon(1e-6));
  }
  CHECK(enc->encodeSentence("The King, well-known. Don't!") == e.sentence);
  // Same text, second encoder: same floats.
  auto enc2 = makeEncoder(o);
  auto e2 = enc2->encode("The King, well-known. Don't!");
  CHECK(e2.words == e.words);
  CHECK(e2.sentence == e.sentence);
  // A hyphenated word with an unknown part falls back as a whole.
  std::vector<float> out(4);
  auto* genc = dynamic_cast<const GloveEncoder*>(enc.get());
  REQUIRE(genc);
  CHECK(genc->wordVector("king", out.data()));
  CHECK_FALSE(genc->wordVector("king-kong", out.data()));
  CHECK_FALSE(genc->wordVector("zzzz", out.data()));
  // Empty text: no rows, zero sentence.
  auto empty = enc->encode("   ");
  CHECK(empty.tokens.empty());
  CHECK(empty.sentence == std::vector<float>(4, 0.0f));
  // Only punctuation: the punctuation rows are averaged.
  auto quote = enc->encode("\"");
  CHECK(quote.sentence == vec(*g, "\""));
}

TEST_CASE("glove: missing and damaged cache files give typed errors") {
  Fixture fx;
  const std::string missing = (fx.dir / "nope.sgv").string();
  try {
    GloveVectors::open(missing);
    FAIL("no throw");
  } catch (const engine::Error& e) {
    CHECK(e.code() == Code::kNotFound);
    CHECK(std::string(e.what()).find(missing) != std::string::npos);
    CHECK(std::string(e.what()).find("glove-convert") != std::string::npos);
    CHECK(std::string(e.what()).find("setup.sh") != std::string::npos);
  }
  EncoderOptions o;
  o.kind = "glove";
  o.path = missing;
  CHECK(codeOf([&] { makeEncoder(o); }) == Code::kNotFound);

  const std::string good = readFile(fx.sgv);
  auto damaged = [&](const std::string& bytes) {
    writeFile(fx.dir / "bad.sgv", bytes);
    return codeOf([&] { GloveVectors::open((fx.dir / "bad.sgv").string()); });
  };
  CHECK(damaged("") == Code::kBadInput);
  CHECK(damaged("not a cache at all, just some text that is long enough for a header....") ==
        Code::kBadInput);
  CHECK(damaged(good.substr(0, 64)) == Code::kBadInput);               // header cut
  CHECK(damaged(good.substr(0, good.size() / 2)) == Code::kBadInput);  // truncated
  CHECK(damaged(good.substr(0, good.size() - 1)) == Code::kBadInput);  // one byte short
  CHECK(damaged(good + std::string(64, '\0')) == Code::kBadInput);     // trailing bytes
  std::string v2 = good;
  v2[8] = 2;  // format version 2
  CHECK(damaged(v2) == Code::kBadInput);
  std::string slots = good;
  slots[28] = 3;  // table_slots not a power of two
  CHECK(damaged(slots) == Code::kBadInput);
  std::string off = good;
  off[32] = 0x40;  // vectors section moved past the file's end
  off[33] = 0x7f;
  CHECK(damaged(off) == Code::kBadInput);

  // A flipped bit in a vector: opens (header intact) but fails verification.
  std::string flipped = good;
  flipped[128 + 5] ^= 0x10;
  writeFile(fx.dir / "flip.sgv", flipped);
  auto g = GloveVectors::open((fx.dir / "flip.sgv").string());
  CHECK_FALSE(g->verify());
  CHECK(codeOf([&] { GloveVectors::open((fx.dir / "flip.sgv").string(), true); }) ==
        Code::kBadInput);
}

TEST_CASE("glove: bad packages are refused and leave nothing behind") {
  testing::TempDir dir;
  const fs::path out = dir / "out.sgv";
  auto convert = [&](const std::string& json) {
    writeFile(dir / "p.json", json);
    return codeOf([&] { convertWinkJson((dir / "p.json").string(), out.string()); });
  };
  const std::string pkg = kPackage;
  CHECK(convert(pkg.substr(0, pkg.size() / 2)) == Code::kBadInput);  // truncated
  CHECK(convert(pkg.substr(0, pkg.size() - 1)) == Code::kBadInput);  // last brace missing
  CHECK(convert(pkg + "x") == Code::kBadInput);                      // trailing garbage
  CHECK(convert("[1,2,3]") == Code::kBadInput);
  CHECK(convert("{\"dimensions\":4}") == Code::kBadInput);  // no vectors
  CHECK(convert("{\"vectors\":{}}") == Code::kBadInput);
  CHECK(convert(R"({"dimensions":2,"vectors":{"a":[1,2],"b":[1,2,3]}})") == Code::kBadInput);
  CHECK(convert(R"({"dimensions":3,"vectors":{"a":[1,2],"b":[1,2]}})") == Code::kBadInput);
  CHECK(convert(R"({"dimensions":2,"vectors":{"a":[1,2],"a":[3,4]}})") == Code::kBadInput);
  CHECK(convert(R"({"size":3,"dimensions":2,"vectors":{"a":[1,2],"b":[3,4]}})") == Code::kBadInput);
  CHECK(convert(R"({"dimensions":2,"wordIndex":2,"vectors":{"a":[1,2,0],"b":[3,4,0]}})") ==
        Code::kBadInput);  // two words with rank 0
  CHECK(convert(R"({"dimensions":2,"vectors":{"a":[1,"x"]}})") == Code::kBadInput);
  CHECK(convert(R"({"dimensions":2,"vectors":{"a":[1,1e999]}})") == Code::kBadInput);
  CHECK(convert(R"({"dimensions":2,"vectors":{"a\q":[1,2]}})") == Code::kBadInput);
  CHECK_FALSE(fs::exists(out));
  CHECK_FALSE(fs::exists(out.string() + ".tmp"));
  CHECK(codeOf([&] { convertWinkJson((dir / "none.json").string(), out.string()); }) ==
        Code::kNotFound);
  try {
    writeFile(dir / "p.json", pkg.substr(0, 200));
    convertWinkJson((dir / "p.json").string(), out.string());
  } catch (const engine::Error& e) {
    CHECK(std::string(e.what()).find("byte") != std::string::npos);
  }
}

TEST_CASE("glove: order of appearance without ranks; unknown keys skipped") {
  testing::TempDir dir;
  writeFile(
      dir / "p.json",
      R"( {"meta":{"x":[true,false,null,"s",{"y":-1.5e3}]},"vectors":{"b":[3,4],"a":[1,2]}} )");
  auto rep = convertWinkJson((dir / "p.json").string(), (dir / "o.sgv").string());
  CHECK(rep.words == 2);
  CHECK(rep.dim == 2);
  auto g = GloveVectors::open((dir / "o.sgv").string(), true);
  CHECK(g->word(0) == "b");
  CHECK(g->word(1) == "a");
  CHECK(vec(*g, "a") == std::vector<float>{1, 2});
}

TEST_CASE("glove: defaultGlovePath follows $SGDB_GLOVE") {
  const char* old = std::getenv("SGDB_GLOVE");
  std::string saved = old ? old : "";
  ::setenv("SGDB_GLOVE", "/somewhere/vectors.sgv", 1);
  CHECK(defaultGlovePath() == "/somewhere/vectors.sgv");
  ::unsetenv("SGDB_GLOVE");
  CHECK(defaultGlovePath().size() > std::string("/glove-100d.sgv").size());
  CHECK(defaultGlovePath().ends_with("/glove-100d.sgv"));
  if (old) ::setenv("SGDB_GLOVE", saved.c_str(), 1);
}

TEST_CASE("glove: the real converted cache (skipped when absent)") {
  const std::string path = defaultGlovePath();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    MESSAGE("skipped: no GloVe cache at " << path << " (run ./setup.sh or sgdb glove-convert)");
    return;
  }
  auto g = GloveVectors::open(path);
  CHECK(g->dim() == 100);
  CHECK(g->size() > 300000);
  auto v = [&](const char* w) { return vec(*g, w); };
  CHECK(cosine(v("king"), v("queen")) > cosine(v("king"), v("banana")));
  CHECK(cosine(v("fridge"), v("refrigerator")) > cosine(v("fridge"), v("sofa")));
  for (const char* w : {"the", "apple", "kitchen", "table", "robot", "countertop", "not"})
    CHECK(g->find(w) >= 0);
  GloveEncoder enc(std::shared_ptr<const GloveVectors>(std::move(g)));
  auto a = enc.encodeSentence("put the apple in the fridge");
  auto b = enc.encodeSentence("place an apple into the refrigerator");
  auto c = enc.encodeSentence("turn on the television");
  CHECK(cosine(a, b) > cosine(a, c));
  auto e = enc.encode("Don't drop the robot's cup");
  CHECK(e.tokens == std::vector<std::string>{"do", "n't", "drop", "the", "robot", "'s", "cup"});
}

}  // namespace
}  // namespace sgdb::planner
