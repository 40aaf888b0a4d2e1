// Internal to planner/: not installed (public headers: cmake/SgdbInstall.cmake).
// Caching of text encodings: in memory (bounded LRU) and in a persistent store (torch-free
// header).
//
//   auto enc = std::make_shared<CachedEncoder>(makeEncoder({}), CacheOptions{});
//   enc->encode("bring the apple");   // miss: encoded and remembered
//   enc->encode("bring the apple");   // hit
//   enc->stats();                     // {hits 1, misses 1, ...}
//
// Keys.  In memory: the text itself.  In the store: (encoder id, textHash(text)) where
// textHash is FNV-1a 64 of the text's UTF-8 bytes (planner/text_encoder.h); the stored blob
// carries the text too, so a 64-bit collision reads as a miss, never as a wrong embedding.
//
// Layering: storage/ sits below planner/ and must not include planner headers, so the SQLite
// table is implemented in storage/ with plain types (encoder id TEXT, text hash INTEGER, blob
// BLOB; primary key (encoder id, text hash)) and adapted to EmbeddingStore on the planner side.
// The blob format is owned here: serializeEncoding / deserializeEncoding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

#include "planner/text_encoder.h"

namespace sgdb::planner {

// A persistent map (encoder id, text hash) -> blob.  Implementations must be safe to call from
// several threads, or be used from one.  get() returns nullopt for an absent key; put()
// replaces an existing value.  Failures throw engine::Error (kStorage, kBusy, ...).
class EmbeddingStore {
 public:
  virtual ~EmbeddingStore() = default;
  virtual std::optional<std::string> get(std::string_view encoder_id, std::uint64_t text_hash) = 0;
  virtual void put(std::string_view encoder_id, std::uint64_t text_hash, std::string_view blob) = 0;
};

// An EmbeddingStore in memory (for tests, and a reference for the SQLite one).
class MemoryEmbeddingStore final : public EmbeddingStore {
 public:
  std::optional<std::string> get(std::string_view encoder_id, std::uint64_t text_hash) override;
  void put(std::string_view encoder_id, std::uint64_t text_hash, std::string_view blob) override;
  std::size_t size() const;

 private:
  mutable std::mutex mu_;
  std::unordered_map<std::string, std::string> map_;  // encoder id + '\0' + hash -> blob
};

// Blob of an encoding, version 1, little-endian:
//   u32 magic "SGE1", u32 dim, u32 token count T, u32 text bytes, the text, then per token
//   (u32 bytes, bytes), then T x dim float32 words, then dim float32 sentence.
std::string serializeEncoding(std::string_view text, const TextEncoding& e);
// The encoding stored in blob, or nullopt if the blob is malformed, of another dim, or was
// made for another text (a hash collision).
std::optional<TextEncoding> deserializeEncoding(std::string_view blob, std::string_view text,
                                                int dim);

struct CacheOptions {
  // Encodings kept in memory (least recently used dropped first); 0 = no memory cache.
  std::size_t max_entries = 4096;
  // Persistent store consulted on a memory miss and filled on an encoder call; nullptr = none.
  std::shared_ptr<EmbeddingStore> store;
};

struct CacheStats {
  std::uint64_t hits = 0;          // found in memory
  std::uint64_t store_hits = 0;    // found in the persistent store
  std::uint64_t misses = 0;        // computed by the wrapped encoder
  std::uint64_t evictions = 0;     // dropped from memory to respect max_entries
  std::uint64_t store_errors = 0;  // store get/put that threw (the encoding is still returned)
  std::uint64_t lookups() const { return hits + store_hits + misses; }
};

// A TextEncoder that remembers the encodings of another.  Same id() and dim() as the wrapped
// encoder, same results.  Thread-safe; the wrapped encoder and the store are called outside the
// lock.  A failing store never fails encode(): its errors are counted in stats().store_errors.
class CachedEncoder final : public TextEncoder {
 public:
  // REQUIRES: inner != nullptr (else engine::Error(kInvalidArgument)).
  explicit CachedEncoder(std::shared_ptr<const TextEncoder> inner, CacheOptions opts = {});
  CachedEncoder(const CachedEncoder&) = delete;
  CachedEncoder& operator=(const CachedEncoder&) = delete;

  std::string id() const override { return id_; }
  int dim() const override { return dim_; }
  TextEncoding encode(std::string_view text) const override;
  std::vector<float> encodeSentence(std::string_view text) const override;

  CacheStats stats() const;
  void resetStats();
  void clear();              // empties the memory cache (not the store)
  std::size_t size() const;  // encodings in memory
  const TextEncoder& inner() const { return *inner_; }

 private:
  using Entry = std::pair<std::string, std::shared_ptr<const TextEncoding>>;
  std::shared_ptr<const TextEncoding> lookup(std::string_view text) const;

  std::shared_ptr<const TextEncoder> inner_;
  CacheOptions opts_;
  std::string id_;
  int dim_;
  mutable std::mutex mu_;
  mutable std::list<Entry> lru_;  // most recent first
  mutable std::unordered_map<std::string_view, std::list<Entry>::iterator> index_;
  mutable CacheStats stats_;
};

}  // namespace sgdb::planner
