#include <doctest/doctest.h>

#include "planner/embedding_cache.h"
#include "planner/sqlite_embedding_store.h"
#include "planner/text_encoder.h"
#include "storage/embedding_table.h"
#include "tests/test_util.h"

using namespace sgdb;

TEST_CASE("encodings cached in the database serve a fresh process without re-encoding") {
  testing::TempDir d;
  const std::string path = (d / "emb.db").string();
  planner::EncoderOptions eo;
  eo.kind = "hashing";
  std::shared_ptr<const planner::TextEncoder> enc = planner::makeEncoder(eo);
  planner::TextEncoding first;
  {
    auto db = storage::Store::open(path);
    auto store = std::make_shared<planner::SqliteEmbeddingStore>(*db);
    planner::CacheOptions co;
    co.store = store;
    planner::CachedEncoder c(enc, co);
    first = c.encode("bring the yellow box to the table");
    CHECK(c.stats().misses == 1);
    CHECK(storage::EmbeddingTable(*db).count(enc->id()) == 1);
  }
  auto db = storage::Store::open(path);
  auto store = std::make_shared<planner::SqliteEmbeddingStore>(*db);
  planner::CacheOptions co;
  co.store = store;
  planner::CachedEncoder c(enc, co);
  auto again = c.encode("bring the yellow box to the table");
  CHECK(c.stats().store_hits == 1);
  CHECK(c.stats().misses == 0);
  CHECK(again.sentence == first.sentence);
  CHECK(again.tokens == first.tokens);
}
