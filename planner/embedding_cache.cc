#include "planner/embedding_cache.h"

#include <cstring>

#include "engine/error.h"

namespace sgdb::planner {
namespace {

constexpr std::uint32_t kBlobMagic = 0x31454753;  // "SGE1" little-endian

void putU32(std::string& out, std::uint32_t v) {
  char b[4];
  std::memcpy(b, &v, 4);
  out.append(b, 4);
}

class Reader {
 public:
  explicit Reader(std::string_view b) : b_(b) {}
  bool u32(std::uint32_t& v) {
    if (b_.size() - pos_ < 4) return false;
    std::memcpy(&v, b_.data() + pos_, 4);
    pos_ += 4;
    return true;
  }
  bool bytes(std::size_t n, std::string_view& v) {
    if (b_.size() - pos_ < n) return false;
    v = b_.substr(pos_, n);
    pos_ += n;
    return true;
  }
  bool floats(std::size_t n, std::vector<float>& v) {
    if (n > (b_.size() - pos_) / 4) return false;
    v.resize(n);
    if (n) std::memcpy(v.data(), b_.data() + pos_, n * 4);
    pos_ += n * 4;
    return true;
  }
  bool done() const { return pos_ == b_.size(); }

 private:
  std::string_view b_;
  std::size_t pos_ = 0;
};

std::string storeKey(std::string_view encoder_id, std::uint64_t text_hash) {
  std::string k(encoder_id);
  k += '\0';
  k.append(reinterpret_cast<const char*>(&text_hash), sizeof text_hash);
  return k;
}

}  // namespace

std::optional<std::string> MemoryEmbeddingStore::get(std::string_view encoder_id,
                                                     std::uint64_t text_hash) {
  std::lock_guard<std::mutex> lk(mu_);
  auto it = map_.find(storeKey(encoder_id, text_hash));
  if (it == map_.end()) return std::nullopt;
  return it->second;
}

void MemoryEmbeddingStore::put(std::string_view encoder_id, std::uint64_t text_hash,
                               std::string_view blob) {
  std::lock_guard<std::mutex> lk(mu_);
  map_[storeKey(encoder_id, text_hash)] = std::string(blob);
}

std::size_t MemoryEmbeddingStore::size() const {
  std::lock_guard<std::mutex> lk(mu_);
  return map_.size();
}

std::string serializeEncoding(std::string_view text, const TextEncoding& e) {
  const std::size_t dim = e.sentence.size();
  if (e.words.size() != e.tokens.size() * dim)
    throw engine::Error(engine::Code::kInvalidArgument,
                        "serializeEncoding: words is not tokens x dim");
  std::string out;
  out.reserve(16 + text.size() + 4 * (e.words.size() + dim + e.tokens.size()));
  putU32(out, kBlobMagic);
  putU32(out, static_cast<std::uint32_t>(dim));
  putU32(out, static_cast<std::uint32_t>(e.tokens.size()));
  putU32(out, static_cast<std::uint32_t>(text.size()));
  out.append(text);
  for (const auto& t : e.tokens) {
    putU32(out, static_cast<std::uint32_t>(t.size()));
    out.append(t);
  }
  out.append(reinterpret_cast<const char*>(e.words.data()), e.words.size() * 4);
  out.append(reinterpret_cast<const char*>(e.sentence.data()), dim * 4);
  return out;
}

std::optional<TextEncoding> deserializeEncoding(std::string_view blob, std::string_view text,
                                                int dim) {
  Reader r(blob);
  std::uint32_t magic = 0, d = 0, count = 0, text_len = 0;
  if (!r.u32(magic) || magic != kBlobMagic || !r.u32(d) || dim < 0 ||
      d != static_cast<std::uint32_t>(dim) || !r.u32(count) || !r.u32(text_len))
    return std::nullopt;
  std::string_view stored_text;
  if (!r.bytes(text_len, stored_text) || stored_text != text) return std::nullopt;
  TextEncoding e;
  for (std::uint32_t i = 0; i < count; ++i) {
    std::uint32_t n = 0;
    std::string_view tok;
    if (!r.u32(n) || !r.bytes(n, tok)) return std::nullopt;
    e.tokens.emplace_back(tok);
  }
  if (!r.floats(static_cast<std::size_t>(count) * d, e.words) || !r.floats(d, e.sentence) ||
      !r.done())
    return std::nullopt;
  return e;
}

CachedEncoder::CachedEncoder(std::shared_ptr<const TextEncoder> inner, CacheOptions opts)
    : inner_(std::move(inner)), opts_(std::move(opts)) {
  if (!inner_) throw engine::Error(engine::Code::kInvalidArgument, "CachedEncoder: no encoder");
  id_ = inner_->id();
  dim_ = inner_->dim();
}

std::shared_ptr<const TextEncoding> CachedEncoder::lookup(std::string_view text) const {
  if (opts_.max_entries > 0) {
    std::lock_guard<std::mutex> lk(mu_);
    if (auto it = index_.find(text); it != index_.end()) {
      lru_.splice(lru_.begin(), lru_, it->second);
      ++stats_.hits;
      return it->second->second;
    }
  }
  std::shared_ptr<const TextEncoding> found;
  bool from_store = false, store_failed = false;
  const std::uint64_t hash = textHash(text);
  if (opts_.store) {
    try {
      if (auto blob = opts_.store->get(id_, hash))
        if (auto e = deserializeEncoding(*blob, text, dim_)) {
          found = std::make_shared<const TextEncoding>(std::move(*e));
          from_store = true;
        }
    } catch (const std::exception&) {
      store_failed = true;
    }
  }
  if (!found) {
    found = std::make_shared<const TextEncoding>(inner_->encode(text));
    if (opts_.store) {
      try {
        opts_.store->put(id_, hash, serializeEncoding(text, *found));
      } catch (const std::exception&) {
        store_failed = true;
      }
    }
  }
  std::lock_guard<std::mutex> lk(mu_);
  ++(from_store ? stats_.store_hits : stats_.misses);
  if (store_failed) ++stats_.store_errors;
  if (opts_.max_entries == 0) return found;
  if (auto it = index_.find(text); it != index_.end()) return it->second->second;  // a race
  lru_.emplace_front(std::string(text), found);
  index_.emplace(lru_.front().first, lru_.begin());
  while (lru_.size() > opts_.max_entries) {
    index_.erase(lru_.back().first);
    lru_.pop_back();
    ++stats_.evictions;
  }
  return found;
}

TextEncoding CachedEncoder::encode(std::string_view text) const { return *lookup(text); }

std::vector<float> CachedEncoder::encodeSentence(std::string_view text) const {
  return lookup(text)->sentence;
}

CacheStats CachedEncoder::stats() const {
  std::lock_guard<std::mutex> lk(mu_);
  return stats_;
}

void CachedEncoder::resetStats() {
  std::lock_guard<std::mutex> lk(mu_);
  stats_ = {};
}

void CachedEncoder::clear() {
  std::lock_guard<std::mutex> lk(mu_);
  index_.clear();
  lru_.clear();
}

std::size_t CachedEncoder::size() const {
  std::lock_guard<std::mutex> lk(mu_);
  return lru_.size();
}

}  // namespace sgdb::planner
