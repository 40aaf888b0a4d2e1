// Internal to storage/: not installed (public headers: cmake/SgdbInstall.cmake).
// The persistent text-embedding cache: table `embedding` keyed by encoder id +
// 64-bit text hash (schema/001_init.sql).  Blobs are opaque here (the planner
// serialises encodings; planner/embedding_cache.h).  Non-copyable; borrows the
// Store, which must outlive it.  Not thread-safe (one per Store).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "storage/store.h"

namespace sgdb::storage {

class EmbeddingTable {
 public:
  explicit EmbeddingTable(Store& store) : store_(store) {}
  EmbeddingTable(const EmbeddingTable&) = delete;
  EmbeddingTable& operator=(const EmbeddingTable&) = delete;

  std::optional<std::string> get(std::string_view encoder_id, std::uint64_t text_hash) const;
  // Inserts or replaces; `dim` is recorded for inspection.
  void put(std::string_view encoder_id, std::uint64_t text_hash, std::string_view blob, int dim);
  std::int64_t count(std::string_view encoder_id = {}) const;

 private:
  Store& store_;
};

}  // namespace sgdb::storage
