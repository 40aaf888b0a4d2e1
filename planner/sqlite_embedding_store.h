// Internal to planner/: not installed (public headers: cmake/SgdbInstall.cmake).
// An EmbeddingStore (planner/embedding_cache.h) over a Store's `embedding`
// table, so a planning process re-encodes a node sentence or instruction only
// once per encoder, across runs.  Borrows the Store (must outlive this);
// serialises access with a mutex (CachedEncoder may call from several threads).
#pragma once

#include <mutex>

#include "planner/embedding_cache.h"
#include "storage/embedding_table.h"
#include "storage/store.h"

namespace sgdb::planner {

class SqliteEmbeddingStore final : public EmbeddingStore {
 public:
  explicit SqliteEmbeddingStore(storage::Store& store) : table_(store) {}
  std::optional<std::string> get(std::string_view encoder_id, std::uint64_t text_hash) override;
  void put(std::string_view encoder_id, std::uint64_t text_hash, std::string_view blob) override;

 private:
  std::mutex mu_;
  storage::EmbeddingTable table_;
};

}  // namespace sgdb::planner
