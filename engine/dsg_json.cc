#include "engine/dsg_json.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <limits>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/grid_json.h"
#include "engine/json_internal.h"

namespace sgdb::engine::dsg {

using json = nlohmann::json;
using ojson = nlohmann::ordered_json;

namespace {

using json_input::bad;
using json_input::parseJson;

constexpr std::uint64_t kIndexMask = (std::uint64_t{1} << 56) - 1;
constexpr std::uint64_t symbol(char c, std::uint64_t index) {
  return (static_cast<std::uint64_t>(static_cast<unsigned char>(c)) << 56) | index;
}

// A non-negative integer (DSG ids are uint64: they pass int64's range when the
// category char is 0x80 or more).
std::optional<std::uint64_t> asU64(const json& v) {
  if (v.is_number_unsigned()) return v.get<std::uint64_t>();
  if (v.is_number_integer() && v.get<std::int64_t>() >= 0)
    return static_cast<std::uint64_t>(v.get<std::int64_t>());
  return std::nullopt;
}

std::optional<std::int64_t> asInt(const json& v) {
  if (v.is_number_unsigned()) {
    auto u = v.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
      return std::nullopt;
    return static_cast<std::int64_t>(u);
  }
  if (v.is_number_integer()) return v.get<std::int64_t>();
  return std::nullopt;
}

struct Version {
  int major = 1, minor = 0, patch = 0;
  bool operator<(const Version& o) const {
    return std::tie(major, minor, patch) < std::tie(o.major, o.minor, o.patch);
  }
};

enum class Kind { kObject, kAgent, kPlace, kRoom, kBuilding, kOther };

using Vec3 = std::array<double, 3>;
using Quat = std::array<double, 4>;  // w x y z

struct Box {
  std::string type;  // AABB, RAABB, OBB
  Vec3 center{}, dims{};
  Quat rot{1, 0, 0, 0};
  bool rotated() const { return type != "AABB"; }
  double volume() const { return dims[0] * dims[1] * dims[2]; }
};

struct Sgdb {  // attributes.metadata.sgdb of a file sgdb wrote
  std::optional<NodeId> id;
  std::string type, color, state;
  std::optional<std::string> label;
  std::optional<std::vector<std::string>> operations;
};

struct Rec {
  std::uint64_t id = 0;
  std::int64_t layer = 0, partition = 0;
  Kind kind = Kind::kOther;
  std::string kind_name;  // for the report of dropped nodes
  std::string sym;        // "O(11)"
  std::optional<Vec3> pos;
  std::optional<Box> box;
  std::optional<std::int64_t> semantic;
  std::string name, color;
  std::optional<Sgdb> sgdb;
  std::vector<std::size_t> adj;  // neighbours (record indexes), in edge order
};

Vec3 readVec3(const json& v, std::string_view where, const std::string& ctx, const char* key) {
  if (!v.is_array() || v.size() != 3)
    bad(where, fmt::format("{}: \"{}\" must be an array of 3 numbers", ctx, key));
  Vec3 out{};
  for (std::size_t i = 0; i < 3; ++i) {
    if (!v[i].is_number())
      bad(where, fmt::format("{}: \"{}\" must be an array of 3 numbers", ctx, key));
    out[i] = v[i].get<double>();
    if (!std::isfinite(out[i])) bad(where, fmt::format("{}: \"{}\" is not finite", ctx, key));
  }
  return out;
}

Quat readQuat(const json& v, std::string_view where, const std::string& ctx, const char* key) {
  if (!v.is_object()) bad(where, fmt::format("{}: \"{}\" must be an object {{w,x,y,z}}", ctx, key));
  Quat q{};
  const char* names[] = {"w", "x", "y", "z"};
  for (int i = 0; i < 4; ++i) {
    auto it = v.find(names[i]);
    if (it == v.end() || !it->is_number())
      bad(where, fmt::format("{}: \"{}\" needs a number \"{}\"", ctx, key, names[i]));
    q[i] = it->get<double>();
  }
  return q;
}

std::optional<Box> readBox(const json& b, std::string_view where, const std::string& ctx) {
  if (!b.is_object()) bad(where, ctx + ": \"bounding_box\" must be an object");
  auto t = b.find("type");
  if (t == b.end() || t->is_null()) return std::nullopt;
  if (!t->is_string()) bad(where, ctx + ": bounding_box \"type\" must be a string");
  std::string type = t->get<std::string>();
  if (type == "INVALID") return std::nullopt;
  if (type != "AABB" && type != "RAABB" && type != "OBB")
    bad(where,
        fmt::format("{}: unknown bounding_box type \"{}\" (INVALID, AABB, RAABB, OBB)", ctx, type));
  Box box;
  box.type = type;
  if (b.contains("dimensions")) {  // Spark-DSG 1.0.3 on
    box.dims = readVec3(b["dimensions"], where, ctx, "bounding_box.dimensions");
    if (!b.contains("world_P_center")) bad(where, ctx + ": bounding_box has no \"world_P_center\"");
    box.center = readVec3(b["world_P_center"], where, ctx, "bounding_box.world_P_center");
  } else if (b.contains("min") && b.contains("max")) {  // legacy: min / max
    Vec3 lo = readVec3(b["min"], where, ctx, "bounding_box.min");
    Vec3 hi = readVec3(b["max"], where, ctx, "bounding_box.max");
    for (int i = 0; i < 3; ++i) box.dims[i] = hi[i] - lo[i];
    if (b.contains("world_P_center"))
      box.center = readVec3(b["world_P_center"], where, ctx, "bounding_box.world_P_center");
    else
      for (int i = 0; i < 3; ++i) box.center[i] = (lo[i] + hi[i]) / 2;
  } else {
    bad(where, ctx + ": bounding_box needs \"dimensions\" (or legacy \"min\" and \"max\")");
  }
  for (double d : box.dims)
    if (d < 0) bad(where, ctx + ": bounding_box has a negative dimension");
  if (box.rotated() && b.contains("world_R_center"))
    box.rot = readQuat(b["world_R_center"], where, ctx, "bounding_box.world_R_center");
  return box;
}

std::optional<std::string> readString(const json& a, const char* key, std::string_view where,
                                      const std::string& ctx) {
  auto it = a.find(key);
  if (it == a.end() || it->is_null()) return std::nullopt;
  if (!it->is_string()) bad(where, fmt::format("{}: \"{}\" must be a string", ctx, key));
  return it->get<std::string>();
}

std::string readColor(const json& c, std::string_view where, const std::string& ctx) {
  int rgb[3];
  const char* names[] = {"r", "g", "b"};
  for (int i = 0; i < 3; ++i) {
    const json* v = nullptr;
    if (c.is_array() && c.size() >= 3) v = &c[i];
    if (c.is_object() && c.contains(names[i])) v = &c[names[i]];
    auto n = v ? asInt(*v) : std::nullopt;
    if (!n || *n > 255) bad(where, ctx + ": \"color\" must be [r,g,b] or {r,g,b,a} of 0..255");
    rgb[i] = static_cast<int>(*n);
  }
  return fmt::format("#{:02x}{:02x}{:02x}", rgb[0], rgb[1], rgb[2]);
}

Sgdb readSgdb(const json& m, std::string_view where, const std::string& ctx) {
  if (!m.is_object()) bad(where, ctx + ": metadata \"sgdb\" must be an object");
  Sgdb s;
  const std::string c = ctx + ": metadata.sgdb";
  if (m.contains("id")) {
    auto id = asInt(m["id"]);
    if (!id || *id < 0 || *id > grid::kMaxGraphId)
      bad(where, fmt::format("{}: \"id\" must be an integer 0..{}", c, grid::kMaxGraphId));
    s.id = *id;
  }
  s.type = readString(m, "type", where, c).value_or("");
  s.color = readString(m, "color", where, c).value_or("");
  s.state = readString(m, "state", where, c).value_or("");
  s.label = readString(m, "label", where, c);
  if (m.contains("operations")) {
    const json& o = m["operations"];
    if (!o.is_array()) bad(where, c + ": \"operations\" must be an array of strings");
    std::vector<std::string> ops;
    for (const auto& x : o) {
      if (!x.is_string()) bad(where, c + ": \"operations\" must be an array of strings");
      ops.push_back(x.get<std::string>());
    }
    s.operations = std::move(ops);
  }
  return s;
}

// Node::position of a DSG position and box (header comment).
std::vector<double> encodePosition(const Rec& r) {
  std::vector<double> p;
  if (!r.pos && !r.box) return p;
  Vec3 pos = r.pos.value_or(Vec3{0, 0, 0});
  p.assign(pos.begin(), pos.end());
  if (r.box) {
    p.insert(p.end(), r.box->center.begin(), r.box->center.end());
    p.insert(p.end(), r.box->dims.begin(), r.box->dims.end());
    if (r.box->rotated()) p.insert(p.end(), r.box->rot.begin(), r.box->rot.end());
  }
  return p;
}

// v rotated by the inverse of q.
Vec3 rotateInverse(const Quat& q, const Vec3& v) {
  const double w = q[0], x = -q[1], y = -q[2], z = -q[3];
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  if (n == 0) return v;
  const double qw = w / n, ux = x / n, uy = y / n, uz = z / n;
  // t = 2 u x v; v' = v + w t + u x t
  const double tx = 2 * (uy * v[2] - uz * v[1]);
  const double ty = 2 * (uz * v[0] - ux * v[2]);
  const double tz = 2 * (ux * v[1] - uy * v[0]);
  return {v[0] + qw * tx + (uy * tz - uz * ty), v[1] + qw * ty + (uz * tx - ux * tz),
          v[2] + qw * tz + (ux * ty - uy * tx)};
}

// Is p in/on the box: sideways and below within margin, above within on_height.
bool holds(const Box& b, const Vec3& p, double margin, double on_height) {
  Vec3 d{p[0] - b.center[0], p[1] - b.center[1], p[2] - b.center[2]};
  if (b.rotated()) d = rotateInverse(b.rot, d);
  for (int i = 0; i < 2; ++i)
    if (std::abs(d[i]) > b.dims[i] / 2 + margin) return false;
  return d[2] >= -b.dims[2] / 2 - margin && d[2] <= b.dims[2] / 2 + on_height;
}

double dist2(const Vec3& a, const Vec3& b) {
  double s = 0;
  for (int i = 0; i < 3; ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return s;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// The file's own label space (metadata.labelspaces[key]) or {}.
LabelSpace metadataSpace(const json& j, const char* key, std::string_view where) {
  auto m = j.find("metadata");
  if (m == j.end() || !m->is_object()) return {};
  auto ls = m->find("labelspaces");
  if (ls == m->end() || !ls->is_object()) return {};
  auto it = ls->find(key);
  if (it == ls->end()) return {};
  return LabelSpace::parse(it->dump(), fmt::format("{}: metadata.labelspaces.{}", where, key));
}

}  // namespace

// ---- ids ---------------------------------------------------------------------

std::string symbolText(std::uint64_t id) {
  const auto c = static_cast<unsigned char>(id >> 56);
  const std::uint64_t index = id & kIndexMask;
  if (c >= 0x21 && c < 0x7f) return fmt::format("{}({})", static_cast<char>(c), index);
  return fmt::format("{}", id);
}

NodeId dsgToSgdbId(std::uint64_t dsg_id, std::string_view where) {
  const std::uint64_t c = dsg_id >> 56;
  const std::uint64_t index = dsg_id & kIndexMask;
  if (index >= static_cast<std::uint64_t>(kIdCategoryBase))
    bad(where, fmt::format("node {} ({}): index {} is past sgdb's {} per category",
                           symbolText(dsg_id), dsg_id, index, kIdCategoryBase - 1));
  return static_cast<NodeId>(c) * kIdCategoryBase + static_cast<NodeId>(index);
}

std::optional<std::uint64_t> sgdbToDsgId(NodeId id) {
  if (id < kIdCategoryBase) return std::nullopt;
  const NodeId c = id / kIdCategoryBase;
  if (c > 255) return std::nullopt;
  return (static_cast<std::uint64_t>(c) << 56) | static_cast<std::uint64_t>(id % kIdCategoryBase);
}

// ---- label spaces --------------------------------------------------------------

std::optional<std::string> LabelSpace::name(std::int64_t label) const {
  auto it = names.find(label);
  if (it == names.end()) return std::nullopt;
  return it->second;
}

std::optional<std::int64_t> LabelSpace::label(std::string_view n) const {
  for (const auto& [l, s] : names)
    if (s == n) return l;
  return std::nullopt;
}

LabelSpace LabelSpace::parse(std::string_view text, std::string_view where) {
  json j = parseJson(text, where);
  if (j.is_object() && j.contains("label_names")) j = json(j["label_names"]);
  LabelSpace out;
  auto add = [&](const json& lv, const json& nv, const std::string& ctx) {
    auto l = asInt(lv);
    if (!l || *l < 0) bad(where, fmt::format("{}: the label must be an integer >= 0", ctx));
    if (!nv.is_string() || nv.get<std::string>().empty())
      bad(where, fmt::format("{}: the name must be a non-empty string", ctx));
    if (!out.names.emplace(*l, nv.get<std::string>()).second)
      bad(where, fmt::format("{}: label {} is given twice", ctx, *l));
  };
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string& k = it.key();
      std::string ctx = fmt::format("entry \"{}\"", k);
      std::int64_t l = -1;
      if (k.empty() || k.size() > 18 || k.find_first_not_of("0123456789") != std::string::npos)
        bad(where, ctx + ": the key must be a label number");
      l = std::stoll(k);
      add(json(l), it.value(), ctx);
    }
    return out;
  }
  if (!j.is_array())
    bad(where,
        "a label space must be an object {\"5\": \"chair\"}, an array of names, of [label, "
        "name] pairs or of {\"label\", \"name\"} objects");
  for (std::size_t i = 0; i < j.size(); ++i) {
    const json& e = j[i];
    std::string ctx = fmt::format("entry {}", i);
    if (e.is_string())
      add(json(static_cast<std::int64_t>(i)), e, ctx);
    else if (e.is_array() && e.size() == 2)
      add(e[0], e[1], ctx);
    else if (e.is_object() && e.contains("label") && e.contains("name"))
      add(e["label"], e["name"], ctx);
    else
      bad(where, ctx + ": must be a name, a [label, name] pair or {\"label\", \"name\"}");
  }
  return out;
}

const std::vector<std::string>& defaultLargeLabels() {
  static const std::vector<std::string> v = {"appliance",      "armchair",
                                             "bathtub",        "bed",
                                             "bench",          "bookcase",
                                             "bookshelf",      "cabinet",
                                             "chair",          "chest_of_drawers",
                                             "closet",         "couch",
                                             "counter",        "cupboard",
                                             "desk",           "dining table",
                                             "dishwasher",     "dresser",
                                             "fireplace",      "fridge",
                                             "furniture",      "nightstand",
                                             "oven",           "piano",
                                             "refrigerator",   "seating",
                                             "shelf",          "shelving",
                                             "shower",         "sideboard",
                                             "sink",           "sofa",
                                             "stool",          "stove",
                                             "table",          "toilet",
                                             "tv_monitor",     "wardrobe",
                                             "washing machine"};
  return v;
}

// ---- import --------------------------------------------------------------------

ImportResult importDsg(std::string_view text, std::string_view where, const ImportOptions& opt) {
  json j = parseJson(text, where);
  if (!j.is_object()) bad(where, "a Spark-DSG graph must be a JSON object");
  ImportResult res;
  ImportReport& rep = res.report;

  // Header and layers (Spark-DSG io::json::readGraph).
  Version ver;
  bool legacy = true;
  if (auto h = j.find("SPARK_DSG_header"); h != j.end()) {
    const std::string ctx = "SPARK_DSG_header";
    if (!h->is_object() || !h->contains("version") || !(*h)["version"].is_object())
      bad(where, ctx + " must be an object with a \"version\" object");
    const json& v = (*h)["version"];
    int* parts[] = {&ver.major, &ver.minor, &ver.patch};
    const char* keys[] = {"major", "minor", "patch"};
    for (int i = 0; i < 3; ++i) {
      auto x = v.contains(keys[i]) ? asInt(v[keys[i]]) : std::nullopt;
      if (!x || *x > 255)
        bad(where, fmt::format("{}: version needs \"{}\" (0..255)", ctx, keys[i]));
      *parts[i] = static_cast<int>(*x);
    }
    legacy = false;
    rep.format = fmt::format("Spark-DSG {}.{}.{}", ver.major, ver.minor, ver.patch);
    if (auto p = readString(*h, "project_name", where, ctx); p && *p != "main")
      rep.format += fmt::format(" (project {})", *p);
  } else {
    rep.format = "Spark-DSG legacy (no header)";
  }
  const bool has_partitions = !legacy && !(ver < Version{1, 1, 0});

  std::set<std::int64_t> declared;
  bool any_declared = false;
  auto declare = [&](const json& arr, const char* key, bool keys) {
    if (!arr.is_array()) bad(where, fmt::format("\"{}\" must be an array", key));
    any_declared = true;
    for (std::size_t i = 0; i < arr.size(); ++i) {
      const json& e = arr[i];
      auto l = keys && e.is_object() && e.contains("layer") ? asInt(e["layer"]) : asInt(e);
      if (!l) bad(where, fmt::format("{}[{}] must be a layer {}", key, i, keys ? "key" : "id"));
      declared.insert(*l);
    }
  };
  if (j.contains("layer_keys")) declare(j["layer_keys"], "layer_keys", true);
  if (j.contains("layer_ids")) declare(j["layer_ids"], "layer_ids", false);

  // Layer names -> (layer, partition); defaults as DsgLayers::nameToLayerId.
  std::map<std::string, std::pair<std::int64_t, std::int64_t>> names = {
      {"SEGMENTS", {1, 0}},    {"OBJECTS", {2, 0}}, {"PLACES", {3, 0}},
      {"MESH_PLACES", {3, 1}}, {"ROOMS", {4, 0}},   {"BUILDINGS", {5, 0}}};
  if (auto ln = j.find("layer_names"); ln != j.end()) {
    if (!ln->is_object()) bad(where, "\"layer_names\" must be an object");
    for (auto it = ln->begin(); it != ln->end(); ++it) {
      std::optional<std::int64_t> l, p = 0;
      if (it->is_object()) {
        l = it->contains("layer") ? asInt((*it)["layer"]) : std::nullopt;
        p = it->contains("partition") ? asInt((*it)["partition"]) : std::optional<std::int64_t>(0);
      } else {
        l = asInt(*it);
      }
      if (!l || !p)
        bad(where,
            fmt::format("layer_names \"{}\" must be a layer id or {{layer, partition}}", it.key()));
      names[it.key()] = {*l, *p};
      declared.insert(*l);
    }
  }
  if (!any_declared) declared.insert({1, 2, 3, 4, 5});
  auto layerOf = [&](const char* n) { return names[n].first; };
  // The kind of a node on layer l, partition p, and the name the report uses.
  auto kindOf = [&](std::int64_t l, std::int64_t p) -> std::pair<Kind, std::string> {
    static const std::map<std::string, std::pair<Kind, std::string>> known = {
        {"OBJECTS", {Kind::kObject, "objects"}}, {"AGENTS", {Kind::kAgent, "agents"}},
        {"PLACES", {Kind::kPlace, "places"}},    {"MESH_PLACES", {Kind::kPlace, "mesh places"}},
        {"ROOMS", {Kind::kRoom, "rooms"}},       {"BUILDINGS", {Kind::kBuilding, "buildings"}},
        {"SEGMENTS", {Kind::kOther, "segments"}}};
    for (const auto& [n, key] : names) {
      if (key != std::make_pair(l, p)) continue;
      auto k = known.find(n);
      if (k != known.end()) return k->second;
      return {Kind::kOther, lower(n)};
    }
    if (l == layerOf("OBJECTS") && p != 0) return {Kind::kAgent, "agents"};
    if (l == layerOf("PLACES")) return {Kind::kPlace, "places"};
    if (l == layerOf("ROOMS")) return {Kind::kRoom, "rooms"};
    if (l == layerOf("BUILDINGS")) return {Kind::kBuilding, "buildings"};
    return {Kind::kOther,
            p == 0 ? fmt::format("layer {}", l) : fmt::format("layer {} partition {}", l, p)};
  };

  // Nodes.
  auto nit = j.find("nodes");
  if (nit == j.end()) bad(where, "missing \"nodes\"");
  if (!nit->is_array()) bad(where, "\"nodes\" must be an array");
  auto eit = j.find("edges");
  if (eit == j.end()) bad(where, "missing \"edges\"");
  if (!eit->is_array()) bad(where, "\"edges\" must be an array");
  std::vector<Rec> recs;
  recs.reserve(nit->size());
  std::unordered_map<std::uint64_t, std::size_t> by_id;
  for (std::size_t i = 0; i < nit->size(); ++i) {
    const json& nj = (*nit)[i];
    std::string ctx = fmt::format("nodes[{}]", i);
    if (!nj.is_object()) bad(where, ctx + " must be an object");
    Rec r;
    auto id = nj.contains("id") ? asU64(nj["id"]) : std::nullopt;
    if (!id) bad(where, ctx + ": \"id\" must be an integer >= 0 (a NodeSymbol)");
    r.id = *id;
    r.sym = symbolText(r.id);
    ctx = fmt::format("node {} ({})", r.sym, r.id);
    auto layer = nj.contains("layer") ? asInt(nj["layer"]) : std::nullopt;
    if (!layer) bad(where, ctx + ": \"layer\" must be an integer");
    r.layer = *layer;
    if (!declared.count(r.layer))
      bad(where, fmt::format("{}: unknown layer {} (the file declares {})", ctx, r.layer,
                             fmt::join(declared, ", ")));
    if (has_partitions && nj.contains("partition")) {
      auto p = asInt(nj["partition"]);
      if (!p) bad(where, ctx + ": \"partition\" must be an integer");
      r.partition = *p;
    } else if (!has_partitions && nj.contains("timestamp")) {
      r.partition = static_cast<std::int64_t>(r.id >> 56);  // legacy dynamic node
    }
    if (!by_id.emplace(r.id, recs.size()).second)
      bad(where, fmt::format("duplicate node id {} ({})", r.sym, r.id));
    auto ait = nj.find("attributes");
    if (ait == nj.end()) bad(where, ctx + ": missing \"attributes\"");
    const json& a = *ait;
    if (!a.is_object()) bad(where, ctx + ": \"attributes\" must be an object");
    std::tie(r.kind, r.kind_name) = kindOf(r.layer, r.partition);
    if (auto t = readString(a, "type", where, ctx); t && *t == "AgentNodeAttributes")
      r.kind = Kind::kAgent, r.kind_name = "agents";
    if (r.kind == Kind::kObject || r.kind == Kind::kRoom || r.kind == Kind::kBuilding) {
      if (a.contains("position")) r.pos = readVec3(a["position"], where, ctx, "position");
      if (a.contains("bounding_box")) r.box = readBox(a["bounding_box"], where, ctx);
      if (a.contains("semantic_label") && !a["semantic_label"].is_null()) {
        auto s = asInt(a["semantic_label"]);
        if (!s || *s < 0) bad(where, ctx + ": \"semantic_label\" must be an integer >= 0");
        r.semantic = *s;
      }
      r.name = readString(a, "name", where, ctx).value_or("");
      if (opt.keep_color && a.contains("color") && !a["color"].is_null())
        r.color = readColor(a["color"], where, ctx);
      if (auto m = a.find("metadata"); m != a.end() && m->is_object() && m->contains("sgdb"))
        r.sgdb = readSgdb((*m)["sgdb"], where, ctx);
    }
    recs.push_back(std::move(r));
  }
  if (j.contains("mesh") && !j["mesh"].is_null()) rep.mesh = true;

  // Edges (undirected, as Spark-DSG's).
  std::set<std::pair<std::size_t, std::size_t>> seen;
  std::vector<std::pair<std::size_t, std::size_t>> object_edges;  // source, target
  for (std::size_t i = 0; i < eit->size(); ++i) {
    const json& ej = (*eit)[i];
    std::string ctx = fmt::format("edges[{}]", i);
    if (!ej.is_object()) bad(where, ctx + " must be an object");
    std::size_t ends[2];
    const char* keys[] = {"source", "target"};
    for (int k = 0; k < 2; ++k) {
      auto id = ej.contains(keys[k]) ? asU64(ej[keys[k]]) : std::nullopt;
      if (!id) bad(where, fmt::format("{}: \"{}\" must be a node id", ctx, keys[k]));
      auto f = by_id.find(*id);
      if (f == by_id.end())
        bad(where, fmt::format("{}: {} {} ({}) is not a node", ctx, keys[k], symbolText(*id), *id));
      ends[k] = f->second;
    }
    if (ends[0] == ends[1])
      bad(where, fmt::format("{}: an edge from {} to itself", ctx, recs[ends[0]].sym));
    ++rep.edges_read;
    auto key = std::minmax(ends[0], ends[1]);
    if (!seen.insert(key).second) continue;
    recs[ends[0]].adj.push_back(ends[1]);
    recs[ends[1]].adj.push_back(ends[0]);
  }

  // Label spaces.
  LabelSpace objects_space = opt.labels.empty() ? metadataSpace(j, "_l2p0", where) : opt.labels;
  LabelSpace rooms_space =
      opt.room_labels.empty() ? metadataSpace(j, "_l4p0", where) : opt.room_labels;
  auto labelOf = [&](const Rec& r, const LabelSpace& space, bool room) -> std::string {
    if (r.sgdb && r.sgdb->label) return *r.sgdb->label;
    if (r.semantic)
      if (auto n = space.name(*r.semantic)) return *n;
    if (!r.name.empty() && r.name != r.sym) return r.name;
    if (room) return "room";
    if (!r.semantic) return "object";
    ++rep.unknown_labels[*r.semantic];
    return fmt::format("label {}", *r.semantic);
  };
  std::unordered_set<std::string> large_set;
  for (const auto& l : opt.large_labels) large_set.insert(lower(l));

  // The floor (the first building), rooms, objects.
  SceneGraph& g = res.scene;
  g.version = "1.0";
  Node floor;
  floor.id = kFloorId;
  floor.type = std::string(node_type::kFloor);
  std::vector<std::size_t> rooms, objects;
  std::optional<std::size_t> building;
  for (std::size_t i = 0; i < recs.size(); ++i) {
    const Rec& r = recs[i];
    switch (r.kind) {
      case Kind::kBuilding:
        if (!building) {
          building = i;
          floor.position = encodePosition(r);
          if (r.sgdb) {  // a floor sgdb wrote
            floor.label = r.sgdb->label.value_or(r.name);
            floor.color = r.sgdb->color;
            floor.state = r.sgdb->state;
            if (r.sgdb->operations) floor.operations = *r.sgdb->operations;
          }
          res.ids[r.id] = kFloorId;
        } else {
          ++rep.dropped["buildings"];
        }
        break;
      case Kind::kRoom:
        rooms.push_back(i);
        break;
      case Kind::kObject:
        objects.push_back(i);
        break;
      default:
        ++rep.dropped[r.kind_name];
        break;
    }
  }
  if (building)
    rep.notes.push_back(fmt::format("building {} is the floor (node 0)", recs[*building].sym));
  g.addNode(floor);

  EdgeId next_edge = 0;
  auto addIn = [&](NodeId from, NodeId to) {
    Edge e;
    e.id = next_edge++;
    e.type = "in";
    e.source = from;
    e.target = to;
    g.addEdge(e);
  };
  auto sgdbIdOf = [&](const Rec& r) {
    if (r.sgdb && r.sgdb->id) return *r.sgdb->id;
    return dsgToSgdbId(r.id, where);
  };
  auto addNode = [&](const Rec& r, Node n) {
    n.id = sgdbIdOf(r);
    if (n.id == kFloorId || g.hasNode(n.id))
      bad(where, fmt::format("node {} ({}): its sgdb id {} is taken{}", r.sym, r.id, n.id,
                             n.id == kFloorId ? " by the floor" : ""));
    if (r.sgdb) {
      if (!r.sgdb->color.empty()) n.color = r.sgdb->color;
      n.state = r.sgdb->state;
      if (r.sgdb->operations) n.operations = *r.sgdb->operations;
    }
    res.ids[r.id] = n.id;
    g.addNode(n);
    return n.id;
  };

  std::unordered_map<std::size_t, NodeId> room_of_rec;  // room record -> sgdb id
  for (std::size_t i : rooms) {
    const Rec& r = recs[i];
    Node n;
    n.type = std::string(node_type::kRoom);
    n.label = labelOf(r, rooms_space, true);
    n.color = r.color;
    n.position = encodePosition(r);
    room_of_rec[i] = addNode(r, n);
    addIn(kFloorId, room_of_rec[i]);
  }
  NodeId made_room = -1;
  if (rooms.empty() && !objects.empty()) {
    Node n;
    n.id = dsgToSgdbId(symbol('R', 0), where);
    n.type = std::string(node_type::kRoom);
    n.label = "room";
    g.addNode(n);
    addIn(kFloorId, n.id);
    made_room = n.id;
    rep.made_room = true;
    rep.notes.push_back(
        fmt::format("the file has no room: the objects are in room {} (R(0))", n.id));
  }

  // The room of an object: a room neighbour; else through its places (the
  // nearest place, in hops over place edges, that has a room); else the room
  // nearest by position.
  auto roomFor = [&](std::size_t oi) -> NodeId {
    const Rec& o = recs[oi];
    if (made_room >= 0) return made_room;
    for (std::size_t x : o.adj)
      if (recs[x].kind == Kind::kRoom) return room_of_rec[x];
    if (!o.sgdb) {
      std::deque<std::size_t> q;
      std::unordered_set<std::size_t> visited;
      for (std::size_t x : o.adj)
        if (recs[x].kind == Kind::kPlace && visited.insert(x).second) q.push_back(x);
      while (!q.empty()) {
        std::size_t c = q.front();
        q.pop_front();
        for (std::size_t x : recs[c].adj)
          if (recs[x].kind == Kind::kRoom) return room_of_rec[x];
        for (std::size_t x : recs[c].adj)
          if (recs[x].kind == Kind::kPlace && visited.insert(x).second) q.push_back(x);
      }
    }
    ++rep.nearest_room;
    std::size_t best = rooms.front();
    if (o.pos) {
      double bd = std::numeric_limits<double>::infinity();
      for (std::size_t ri : rooms) {
        if (!recs[ri].pos) continue;
        double d = dist2(*o.pos, *recs[ri].pos);
        if (d < bd) bd = d, best = ri;
      }
    }
    return room_of_rec[best];
  };

  // Large or small.
  std::vector<bool> is_large(recs.size(), false);
  std::vector<std::string> type_of(recs.size());
  std::vector<std::string> label_of(recs.size());
  for (std::size_t i : objects) {
    const Rec& r = recs[i];
    label_of[i] = labelOf(r, objects_space, false);
    std::string type;
    if (r.sgdb && !r.sgdb->type.empty() && r.sgdb->type != node_type::kFloor &&
        r.sgdb->type != node_type::kRoom) {
      type = r.sgdb->type;
    } else {
      bool large = large_set.count(lower(label_of[i])) != 0 ||
                   (opt.large_min_volume > 0 && r.box && r.box->volume() >= opt.large_min_volume);
      type = std::string(large ? node_type::kLarge : node_type::kSmall);
    }
    type_of[i] = type;
    is_large[i] = type == node_type::kLarge;
  }

  std::unordered_map<std::size_t, NodeId> room_by_obj, id_by_obj;
  auto makeObject = [&](std::size_t i) {
    const Rec& r = recs[i];
    Node n;
    n.type = type_of[i];
    n.label = label_of[i];
    n.color = r.color;
    n.position = encodePosition(r);
    if (n.type == node_type::kLarge)
      n.operations = opt.large_operations;
    else if (n.type == node_type::kSmall)
      n.operations = opt.small_operations;
    return n;
  };
  for (std::size_t i : objects) {
    if (!is_large[i]) continue;
    NodeId room = roomFor(i);
    NodeId id = addNode(recs[i], makeObject(i));
    room_by_obj[i] = room;
    id_by_obj[i] = id;
    addIn(room, id);
    ++rep.large;
  }
  for (std::size_t i : objects) {
    if (is_large[i]) continue;
    const Rec& r = recs[i];
    std::optional<NodeId> container;
    for (std::size_t x : r.adj)  // an edge to a large object
      if (recs[x].kind == Kind::kObject && is_large[x]) {
        container = id_by_obj[x];
        break;
      }
    NodeId room = container ? -1 : roomFor(i);
    if (!container && !r.sgdb && r.pos) {  // the smallest large box of its room holding it
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t x : objects) {
        if (!is_large[x] || room_by_obj[x] != room || !recs[x].box) continue;
        if (!holds(*recs[x].box, *r.pos, opt.margin, opt.on_height)) continue;
        if (recs[x].box->volume() < best) best = recs[x].box->volume(), container = id_by_obj[x];
      }
    }
    NodeId id = addNode(r, makeObject(i));
    addIn(container ? *container : room, id);
    if (type_of[i] == node_type::kSmall) ++rep.small;
  }
  rep.rooms = rooms.size() + (rep.made_room ? 1 : 0);
  grid::validateSceneGraph(g, where);
  return res;
}

std::string summary(const ImportReport& r) {
  std::string s = r.format + "\n";
  s += fmt::format("mapped: {} room(s), {} large object(s), {} small object(s) and the floor\n",
                   r.rooms, r.large, r.small);
  if (!r.dropped.empty()) {
    std::vector<std::string> parts;
    for (const auto& [k, n] : r.dropped) parts.push_back(fmt::format("{} {}", n, k));
    s += fmt::format("dropped (not mapped): {}\n", fmt::join(parts, ", "));
  }
  s += fmt::format("edges read: {} (kept as containment only)\n", r.edges_read);
  for (const auto& [l, n] : r.unknown_labels)
    s += fmt::format(
        "semantic label {} is not in the label space ({} node(s), named \"label {}\")\n", l, n, l);
  if (r.nearest_room > 0)
    s += fmt::format("{} object(s) with no room through the DSG edges: put in the nearest room\n",
                     r.nearest_room);
  if (r.mesh) s += "the mesh is not mapped\n";
  for (const auto& n : r.notes) s += n + "\n";
  return s;
}

// ---- export --------------------------------------------------------------------

namespace {

struct LabelNumbers {
  LabelSpace space;
  std::int64_t next = 0;
  explicit LabelNumbers(LabelSpace s) : space(std::move(s)) {
    if (!space.names.empty()) next = space.names.rbegin()->first + 1;
  }
  std::int64_t number(const std::string& label) {
    if (label.empty()) return 0;  // no class; label spaces name none ""
    if (auto l = space.label(label)) return *l;
    if (label.rfind("label ", 0) == 0) {
      std::string digits = label.substr(6);
      if (!digits.empty() && digits.size() <= 18 &&
          digits.find_first_not_of("0123456789") == std::string::npos) {
        std::int64_t n = std::stoll(digits);
        if (!space.names.count(n)) {
          space.names.emplace(n, label);
          next = std::max(next, n + 1);
          return n;
        }
      }
    }
    while (space.names.count(next)) ++next;
    space.names.emplace(next, label);
    return next++;
  }
  ojson json() const {
    ojson a = ojson::array();
    for (const auto& [l, n] : space.names) a.push_back(ojson::array({l, n}));
    return a;
  }
};

ojson quat(double w, double x, double y, double z) {
  return ojson{{"w", w}, {"x", x}, {"y", y}, {"z", z}};
}

}  // namespace

std::string exportDsg(const SceneGraph& g, const ExportOptions& opt) {
  LabelNumbers objects(opt.labels), rooms(opt.room_labels);
  std::unordered_map<NodeId, std::uint64_t> dsg_of;
  std::unordered_map<std::uint64_t, NodeId> taken;
  ojson nodes = ojson::array();
  for (const Node& n : g.nodes()) {
    if (n.blank() || n.type == node_type::kRobot) continue;
    const bool is_floor = n.type == node_type::kFloor;
    const bool is_room = n.type == node_type::kRoom;
    std::uint64_t id;
    if (is_floor)
      id = symbol('B', 0);
    else if (auto d = sgdbToDsgId(n.id))
      id = *d;
    else
      id = symbol(is_room ? 'R' : 'O', static_cast<std::uint64_t>(n.id));
    if (auto [it, fresh] = taken.emplace(id, n.id); !fresh)
      throw Error(Code::kBadInput, fmt::format("cannot export: nodes {} and {} would both be {}",
                                               it->second, n.id, symbolText(id)));
    dsg_of[n.id] = id;
    const auto& p = n.position;
    if (!p.empty() && p.size() != 3 && p.size() != 9 && p.size() != 13)
      throw Error(Code::kBadInput,
                  fmt::format("cannot export node {}: its position has {} numbers (0, 3, 9 or 13: "
                              "x y z [centre dimensions [rotation]])",
                              n.id, p.size()));
    ojson a = ojson::object();
    a["type"] = is_floor  ? "SemanticNodeAttributes"
                : is_room ? "RoomNodeAttributes"
                          : "ObjectNodeAttributes";
    ojson meta = ojson::object();
    if (opt.sgdb_metadata) {
      meta["sgdb"] = ojson{{"id", n.id},       {"type", n.type},   {"label", n.label},
                           {"color", n.color}, {"state", n.state}, {"operations", n.operations}};
    }
    a["metadata"] = meta;
    if (!p.empty()) a["position"] = ojson::array({p[0], p[1], p[2]});
    a["last_update_time_ns"] = 0;
    a["is_active"] = false;
    a["is_predicted"] = false;
    a["name"] = n.label;
    int rgb[3] = {0, 0, 0};
    if (n.color.size() == 7 && n.color[0] == '#' &&
        n.color.find_first_not_of("0123456789abcdefABCDEF", 1) == std::string::npos)
      for (int i = 0; i < 3; ++i) rgb[i] = std::stoi(n.color.substr(1 + 2 * i, 2), nullptr, 16);
    a["color"] = ojson{{"r", rgb[0]}, {"g", rgb[1]}, {"b", rgb[2]}, {"a", 255}};
    if (p.size() >= 9) {
      a["bounding_box"] = ojson{
          {"type", p.size() == 13 ? "OBB" : "AABB"},
          {"dimensions", ojson::array({p[6], p[7], p[8]})},
          {"world_P_center", ojson::array({p[3], p[4], p[5]})},
          {"world_R_center", p.size() == 13 ? quat(p[9], p[10], p[11], p[12]) : quat(1, 0, 0, 0)}};
    } else {
      a["bounding_box"] = ojson{{"type", "INVALID"},
                                {"dimensions", ojson::array({0.0, 0.0, 0.0})},
                                {"world_P_center", ojson::array({0.0, 0.0, 0.0})},
                                {"world_R_center", quat(1, 0, 0, 0)}};
    }
    a["semantic_label"] =
        is_floor ? 0 : (is_room ? rooms.number(n.label) : objects.number(n.label));
    if (!is_floor && !is_room) {
      a["mesh_connections"] = ojson::array();
      a["registered"] = false;
      a["world_R_object"] = quat(1, 0, 0, 0);
    }
    nodes.push_back(ojson{{"id", id},
                          {"layer", is_floor ? 5 : (is_room ? 4 : 2)},
                          {"partition", 0},
                          {"attributes", std::move(a)}});
  }
  ojson edges = ojson::array();
  auto containers = g.containerMap();
  for (const Node& n : g.nodes()) {  // node order: a stable file
    auto c = containers.find(n.id);
    if (c == containers.end() || !dsg_of.count(n.id) || !dsg_of.count(c->second)) continue;
    edges.push_back(ojson{{"source", dsg_of[c->second]},
                          {"target", dsg_of[n.id]},
                          {"info", ojson{{"type", "EdgeAttributes"},
                                         {"metadata", ojson::object()},
                                         {"weight", 1.0},
                                         {"weighted", false}}}});
  }
  ojson out = ojson::object();
  out["SPARK_DSG_header"] =
      ojson{{"project_name", "main"}, {"version", ojson{{"major", 1}, {"minor", 1}, {"patch", 3}}}};
  out["directed"] = false;
  out["multigraph"] = false;
  out["nodes"] = std::move(nodes);
  out["edges"] = std::move(edges);
  ojson keys = ojson::array();
  for (int l : {2, 3, 4, 5}) keys.push_back(ojson{{"layer", l}, {"partition", 0}});
  out["layer_keys"] = keys;
  out["layer_names"] = ojson{{"OBJECTS", ojson{{"layer", 2}, {"partition", 0}}},
                             {"PLACES", ojson{{"layer", 3}, {"partition", 0}}},
                             {"ROOMS", ojson{{"layer", 4}, {"partition", 0}}},
                             {"BUILDINGS", ojson{{"layer", 5}, {"partition", 0}}}};
  out["metadata"] =
      ojson{{"labelspaces", ojson{{"_l2p0", objects.json()}, {"_l4p0", rooms.json()}}}};
  try {
    return out.dump();
  } catch (const ojson::exception& e) {  // a label that is not UTF-8
    throw Error(Code::kBadInput, fmt::format("cannot write DSG JSON: {}", e.what()));
  }
}

}  // namespace sgdb::engine::dsg
