#include "planner/sqlite_embedding_store.h"

#include <cstring>

namespace sgdb::planner {

std::optional<std::string> SqliteEmbeddingStore::get(std::string_view encoder_id,
                                                     std::uint64_t text_hash) {
  std::lock_guard<std::mutex> l(mu_);
  return table_.get(encoder_id, text_hash);
}

void SqliteEmbeddingStore::put(std::string_view encoder_id, std::uint64_t text_hash,
                               std::string_view blob) {
  // The blob header (planner/embedding_cache.h) holds the dim as its second u32.
  std::uint32_t dim = 0;
  if (blob.size() >= 8) std::memcpy(&dim, blob.data() + 4, 4);
  std::lock_guard<std::mutex> l(mu_);
  table_.put(encoder_id, text_hash, blob, static_cast<int>(dim));
}

}  // namespace sgdb::planner
