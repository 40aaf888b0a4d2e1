// sgdb._core: Spark-DSG / Hydra JSON (engine/dsg_json.h, docs/dsg.md) from
// Python: sgdb.dsg_load / dsg_dump on scene graphs, Store.import_dsg /
// export_dsg on a database.
#include <fmt/format.h>

#include "engine/dsg_json.h"
#include "engine/grid_json.h"
#include "python/bindings.h"

namespace sgdb::python {
namespace {

using engine::Code;
using engine::Error;
namespace dsg = engine::dsg;

bool isPath(const py::handle& h) {
  return py::isinstance(h, py::module_::import("os").attr("PathLike"));
}

// A label space given as {label: name}, a list of names, or a JSON file path.
dsg::LabelSpace labelSpace(const py::handle& h, const char* what) {
  dsg::LabelSpace l;
  if (h.is_none()) return l;
  if (py::isinstance<py::dict>(h)) {
    for (auto [k, v] : h.cast<py::dict>()) {
      if (!py::isinstance<py::int_>(k) || !py::isinstance<py::str>(v))
        throw Error(Code::kInvalidArgument,
                    fmt::format("{}: a dict of int label -> str name is expected", what));
      l.names[k.cast<std::int64_t>()] = v.cast<std::string>();
    }
    return l;
  }
  if (py::isinstance<py::list>(h) || py::isinstance<py::tuple>(h)) {
    std::int64_t i = 0;
    for (auto v : h.cast<py::sequence>()) l.names[i++] = py::str(v).cast<std::string>();
    return l;
  }
  if (py::isinstance<py::str>(h) || isPath(h)) {
    auto p = fsPath(h);
    return dsg::LabelSpace::parse(engine::grid::readFile(p), p);
  }
  throw Error(Code::kInvalidArgument,
              fmt::format("{}: a dict, a list of names or a JSON file path is expected", what));
}

// DSG JSON given as a file path or as the text itself (a str starting with '{').
std::pair<std::string, std::string> dsgText(const py::handle& h) {
  if (auto src = jsonSource(h)) return *src;
  throw Error(Code::kInvalidArgument, "a DSG file path or its JSON text is expected");
}

dsg::ImportOptions importOptions(const py::handle& labels, const py::handle& room_labels,
                                 const std::optional<std::vector<std::string>>& large_labels,
                                 double large_min_volume, bool keep_color) {
  dsg::ImportOptions o;
  o.labels = labelSpace(labels, "labels");
  o.room_labels = labelSpace(room_labels, "room_labels");
  if (large_labels) o.large_labels = *large_labels;
  o.large_min_volume = large_min_volume;
  o.keep_color = keep_color;
  return o;
}

py::dict reportDict(const dsg::ImportReport& r) {
  py::dict d;
  d["format"] = r.format;
  d["rooms"] = r.rooms;
  d["large"] = r.large;
  d["small"] = r.small;
  d["dropped"] = r.dropped;
  d["edges_read"] = r.edges_read;
  d["unknown_labels"] = r.unknown_labels;
  d["nearest_room"] = r.nearest_room;
  d["made_room"] = r.made_room;
  d["mesh"] = r.mesh;
  d["notes"] = r.notes;
  d["summary"] = dsg::summary(r);
  return d;
}

py::dict idsDict(const std::map<std::uint64_t, engine::NodeId>& ids) {
  py::dict d;
  for (auto [k, v] : ids) d[py::int_(k)] = v;
  return d;
}

}  // namespace

void bindDsg(py::module_& m, py::class_<PyStore, std::shared_ptr<PyStore>>& store) {
  m.def(
      "dsg_load",
      [](const py::handle& source, const py::handle& labels, const py::handle& room_labels,
         std::optional<std::vector<std::string>> large_labels, double large_min_volume,
         bool keep_color) {
        auto [text, where] = dsgText(source);
        auto opt = importOptions(labels, room_labels, large_labels, large_min_volume, keep_color);
        dsg::ImportResult r;
        {
          py::gil_scoped_release nogil;
          r = dsg::importDsg(text, where, opt);
        }
        return py::make_tuple(r.scene, reportDict(r.report), idsDict(r.ids));
      },
      py::arg("source"), py::kw_only(), py::arg("labels") = py::none(),
      py::arg("room_labels") = py::none(), py::arg("large_labels") = py::none(),
      py::arg("large_min_volume") = 0.0, py::arg("keep_color") = false,
      "Reads a Spark-DSG / Hydra JSON scene graph (a file path or the JSON text) "
      "into an sgdb SceneGraph (docs/dsg.md): returns (scene_graph, report, ids), "
      "report saying what was mapped and dropped, ids mapping DSG node ids to sgdb "
      "node ids.  labels / room_labels: {label: name}, a list of names, or a JSON "
      "label-space file (default: the file's own metadata).  large_labels: the "
      "classes that become large objects (default: furniture).");
  m.def(
      "dsg_dump",
      [](const engine::SceneGraph& g, const py::handle& labels, const py::handle& room_labels,
         bool sgdb_metadata) {
        dsg::ExportOptions o;
        o.labels = labelSpace(labels, "labels");
        o.room_labels = labelSpace(room_labels, "room_labels");
        o.sgdb_metadata = sgdb_metadata;
        py::gil_scoped_release nogil;
        return dsg::exportDsg(g, o);
      },
      py::arg("scene_graph"), py::kw_only(), py::arg("labels") = py::none(),
      py::arg("room_labels") = py::none(), py::arg("sgdb_metadata") = true,
      "A scene graph as Spark-DSG 1.1.3 JSON text (rooms, objects, boxes, semantic "
      "labels through the label space; attributes.metadata.sgdb keeps what a DSG "
      "cannot, so dsg_load(dsg_dump(g)) gives g back).");
  store.def(
      "import_dsg",
      [](PyStore& s, const py::handle& source, const std::string& name, const py::handle& labels,
         const py::handle& room_labels, std::optional<std::vector<std::string>> large_labels,
         double large_min_volume, bool keep_color) {
        auto [text, where] = dsgText(source);
        auto opt = importOptions(labels, room_labels, large_labels, large_min_volume, keep_color);
        auto [info, r] = withStore(s, [&](storage::Store& st) {
          auto res = dsg::importDsg(text, where, opt);  // checked whole before anything is written
          auto id = st.createScene(name, res.scene);
          for (auto& i : st.scenes())
            if (i.id == id) return std::make_pair(i, std::move(res));
          throw Error(Code::kInternal, "import_dsg: scene not found after creating it");
        });
        return py::make_tuple(info, reportDict(r.report), idsDict(r.ids));
      },
      py::arg("source"), py::arg("name"), py::kw_only(), py::arg("labels") = py::none(),
      py::arg("room_labels") = py::none(), py::arg("large_labels") = py::none(),
      py::arg("large_min_volume") = 0.0, py::arg("keep_color") = false,
      "dsg_load, then stores the scene graph as scene `name` (one transaction): "
      "returns (SceneInfo, report, ids).");
  store.def(
      "export_dsg",
      [](PyStore& s, const py::handle& out, const py::handle& scene,
         std::optional<storage::EpisodeId> episode, std::optional<engine::StageIndex> stage,
         const py::handle& labels, const py::handle& room_labels) {
        if (scene.is_none() == !episode.has_value())
          throw Error(Code::kInvalidArgument, "export_dsg: give scene= or episode= (one of them)");
        dsg::ExportOptions o;
        o.labels = labelSpace(labels, "labels");
        o.room_labels = labelSpace(room_labels, "room_labels");
        std::optional<std::string> name;
        std::int64_t sid = 0;
        if (!scene.is_none()) {
          if (py::isinstance<py::str>(scene))
            name = scene.cast<std::string>();
          else
            sid = scene.cast<std::int64_t>();
        }
        const std::string path = out.is_none() ? std::string() : fsPath(out);
        std::string text = withStore(s, [&](storage::Store& st) {
          engine::SceneGraph g;
          if (episode) {
            g = st.snapshot(*episode, stage ? *stage : st.latestStage(*episode)).scene;
          } else {
            if (name) {
              auto id = st.findScene(*name);
              if (!id) throw Error(Code::kNotFound, fmt::format("no scene named '{}'", *name));
              sid = *id;
            }
            g = st.blueprint(sid);
          }
          auto t = dsg::exportDsg(g, o);
          if (!path.empty()) engine::grid::writeFile(path, t);
          return t;
        });
        return text;
      },
      py::arg("out") = py::none(), py::kw_only(), py::arg("scene") = py::none(),
      py::arg("episode") = py::none(), py::arg("stage") = py::none(),
      py::arg("labels") = py::none(), py::arg("room_labels") = py::none(),
      "A scene's blueprint or an episode's stage (default: the newest) as Spark-DSG "
      "JSON; written to `out` (via a temporary file and rename) when given; returns the text.");
}

}  // namespace sgdb::python
