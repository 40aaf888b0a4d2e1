// CachedEncoder: memory LRU, persistent store, hit counting, blob round trip.
#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include <doctest/doctest.h>

#include "engine/error.h"
#include "planner/embedding_cache.h"
#include "planner/hashing_encoder.h"

namespace sgdb::planner {
namespace {

// Counts the calls that reach the real encoder.
class CountingEncoder final : public TextEncoder {
 public:
  std::string id() const override { return inner_.id(); }
  int dim() const override { return inner_.dim(); }
  TextEncoding encode(std::string_view text) const override {
    ++calls;
    return inner_.encode(text);
  }
  mutable std::atomic<int> calls{0};

 private:
  HashingEncoder inner_{16};
};

class FailingStore final : public EmbeddingStore {
 public:
  std::optional<std::string> get(std::string_view, std::uint64_t) override {
    throw engine::Error(engine::Code::kStorage, "disk on fire");
  }
  void put(std::string_view, std::uint64_t, std::string_view) override {
    throw engine::Error(engine::Code::kReadOnly, "read-only");
  }
};

TEST_CASE("cache: memory hits and misses, same results as the encoder") {
  auto counting = std::make_shared<CountingEncoder>();
  CachedEncoder enc(counting, CacheOptions{});
  CHECK(enc.id() == "hashing-v1-16");
  CHECK(enc.dim() == 16);
  HashingEncoder plain(16);
  auto a = enc.encode("pick up the red cup");
  auto b = enc.encode("pick up the red cup");
  auto c = enc.encodeSentence("put it down");
  CHECK(a.words == plain.encode("pick up the red cup").words);
  CHECK(b.sentence == a.sentence);
  CHECK(c == plain.encodeSentence("put it down"));
  CHECK(counting->calls == 2);
  auto s = enc.stats();
  CHECK(s.hits == 1);
  CHECK(s.misses == 2);
  CHECK(s.store_hits == 0);
  CHECK(s.lookups() == 3);
  CHECK(enc.size() == 2);
  enc.resetStats();
  CHECK(enc.stats().lookups() == 0);
  enc.clear();
  CHECK(enc.size() == 0);
  enc.encode("put it down");
  CHECK(enc.stats().misses == 1);
  CHECK(counting->calls == 3);
}

TEST_CASE("cache: LRU bound") {
  auto counting = std::make_shared<CountingEncoder>();
  CacheOptions o;
  o.max_entries = 2;
  CachedEncoder enc(counting, o);
  enc.encode("a");
  enc.encode("b");
  enc.encode("a");  // hit; "b" is now the least recently used
  enc.encode("c");  // evicts "b"
  CHECK(enc.size() == 2);
  CHECK(enc.stats().evictions == 1);
  enc.encode("a");  // still there
  CHECK(enc.stats().hits == 2);
  enc.encode("b");  // gone: recomputed
  CHECK(enc.stats().misses == 4);
  CHECK(counting->calls == 4);

  CacheOptions none;
  none.max_entries = 0;
  CachedEncoder uncached(counting, none);
  uncached.encode("a");
  uncached.encode("a");
  CHECK(uncached.stats().misses == 2);
  CHECK(uncached.size() == 0);
}

TEST_CASE("cache: the persistent store serves a fresh process") {
  auto store = std::make_shared<MemoryEmbeddingStore>();
  auto counting = std::make_shared<CountingEncoder>();
  CacheOptions o;
  o.store = store;
  std::vector<float> first;
  {
    CachedEncoder enc(counting, o);
    first = enc.encode("bring the mug").sentence;
    CHECK(store->size() == 1);
  }
  CachedEncoder again(counting, o);  // empty memory, same store
  auto e = again.encode("bring the mug");
  CHECK(e.sentence == first);
  CHECK(e.tokens == std::vector<std::string>{"bring", "the", "mug"});
  CHECK(again.stats().store_hits == 1);
  CHECK(again.stats().misses == 0);
  CHECK(counting->calls == 1);
  again.encode("bring the mug");
  CHECK(again.stats().hits == 1);

  // Entries are keyed by encoder id: a different encoder does not read them.
  CachedEncoder other(std::make_shared<HashingEncoder>(8), o);
  CHECK(other.encode("bring the mug").sentence.size() == 8);
  CHECK(other.stats().store_hits == 0);
  CHECK(store->size() == 2);
}

TEST_CASE("cache: a failing store is counted, never fatal") {
  CacheOptions o;
  o.store = std::make_shared<FailingStore>();
  CachedEncoder enc(std::make_shared<HashingEncoder>(8), o);
  CHECK(enc.encode("hello").sentence.size() == 8);
  CHECK(enc.stats().store_errors == 1);
  CHECK(enc.stats().misses == 1);
}

TEST_CASE("cache: blob round trip and rejection of foreign blobs") {
  HashingEncoder h(8);
  auto e = h.encode("the robot's arm");
  auto blob = serializeEncoding("the robot's arm", e);
  auto back = deserializeEncoding(blob, "the robot's arm", 8);
  REQUIRE(back);
  CHECK(back->tokens == e.tokens);
  CHECK(back->words == e.words);
  CHECK(back->sentence == e.sentence);
  CHECK_FALSE(deserializeEncoding(blob, "another text", 8));  // hash collision
  CHECK_FALSE(deserializeEncoding(blob, "the robot's arm", 16));
  CHECK_FALSE(deserializeEncoding(blob.substr(0, blob.size() - 1), "the robot's arm", 8));
  CHECK_FALSE(deserializeEncoding(blob + "x", "the robot's arm", 8));
  CHECK_FALSE(deserializeEncoding("", "", 8));
  auto none = deserializeEncoding(serializeEncoding("", h.encode("")), "", 8);
  REQUIRE(none);
  CHECK(none->tokens.empty());
  CHECK(none->sentence == std::vector<float>(8, 0.0f));
}

TEST_CASE("cache: concurrent use") {
  auto counting = std::make_shared<CountingEncoder>();
  CacheOptions o;
  o.max_entries = 8;
  CachedEncoder enc(counting, o);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&enc, t] {
      for (int i = 0; i < 200; ++i) enc.encode("text " + std::to_string((i * 7 + t) % 12));
    });
  for (auto& th : threads) th.join();
  auto s = enc.stats();
  CHECK(s.lookups() == 800);
  CHECK(enc.size() <= 8);
  CHECK(s.misses == static_cast<std::uint64_t>(counting->calls.load()));
}

TEST_CASE("cache: needs an encoder") { CHECK_THROWS_AS(CachedEncoder(nullptr), engine::Error); }

}  // namespace
}  // namespace sgdb::planner
