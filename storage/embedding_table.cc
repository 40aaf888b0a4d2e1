#include "storage/embedding_table.h"

#include "storage/sqlite.h"

namespace sgdb::storage {

namespace {
// SQLite integers are signed 64-bit: store the hash's bit pattern.
std::int64_t key(std::uint64_t h) { return static_cast<std::int64_t>(h); }
}  // namespace

std::optional<std::string> EmbeddingTable::get(std::string_view encoder_id,
                                               std::uint64_t text_hash) const {
  Statement st(store_.connection(),
               "SELECT vec FROM embedding WHERE encoder_id = ?1 AND text_hash = ?2");
  st.bind(1, encoder_id).bind(2, key(text_hash));
  if (!st.step()) return std::nullopt;
  const char* p = static_cast<const char*>(st.blob(0));
  return std::string(p ? p : "", static_cast<std::size_t>(st.bytes(0)));
}

void EmbeddingTable::put(std::string_view encoder_id, std::uint64_t text_hash,
                         std::string_view blob, int dim) {
  Statement st(store_.connection(),
               "INSERT OR REPLACE INTO embedding(encoder_id, text_hash, dim, vec) "
               "VALUES(?1, ?2, ?3, ?4)");
  st.bind(1, encoder_id).bind(2, key(text_hash)).bind(3, dim);
  st.bindBlob(4, blob.data(), static_cast<int>(blob.size()));
  st.run();
}

std::int64_t EmbeddingTable::count(std::string_view encoder_id) const {
  Statement st(store_.connection(),
               "SELECT count(*) FROM embedding WHERE ?1 = '' OR encoder_id = ?1");
  st.bind(1, encoder_id);
  st.step();
  return st.integer(0);
}

}  // namespace sgdb::storage
