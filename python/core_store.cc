// sgdb._core: Store, Episode, SQL, GRID import/export (storage/, query/).
//
// Threads: every call that reads or writes the database releases the GIL and
// holds the Store's mutex (python/bindings.h), so several Python threads may
// share one Store (their calls run one at a time) and other Python threads
// run meanwhile.  For parallel database work, open one Store per thread.
#include <fmt/format.h>
#include <sqlite3.h>

#include <cctype>
#include <list>
#include <variant>

#include "engine/effects.h"
#include "engine/goal.h"
#include "engine/grid_json.h"
#include "python/bindings.h"
#include "query/functions.h"
#include "query/sql_policy.h"
#include "storage/grid_io.h"
#include "storage/sqlite.h"

namespace sgdb::python {
namespace {

using engine::Code;
using engine::Error;
using storage::EpisodeId;
using storage::SceneId;

// ---- SQL values -------------------------------------------------------------------

struct Blob {
  std::string bytes;
};
using Value = std::variant<std::monostate, std::int64_t, double, std::string, Blob>;

Value toValue(const py::handle& h, std::size_t i) {
  if (h.is_none()) return std::monostate{};
  if (py::isinstance<py::bool_>(h)) return static_cast<std::int64_t>(h.cast<bool>());
  if (py::isinstance<py::int_>(h)) {
    try {
      return h.cast<std::int64_t>();
    } catch (const py::cast_error&) {
      throw Error(Code::kInvalidArgument,
                  fmt::format("sql: parameter {} does not fit in 64 bits", i + 1));
    }
  }
  if (py::isinstance<py::float_>(h)) return h.cast<double>();
  if (py::isinstance<py::str>(h)) return h.cast<std::string>();
  if (py::isinstance<py::bytes>(h) || py::isinstance<py::bytearray>(h) ||
      py::isinstance<py::memoryview>(h))
    return Blob{py::bytes(py::reinterpret_borrow<py::object>(h)).cast<std::string>()};
  throw Error(Code::kInvalidArgument,
              fmt::format("sql: parameter {} has type {}; use None, int, float, str or bytes",
                          i + 1, py::str(h.get_type().attr("__name__")).cast<std::string>()));
}

struct SqlResult {
  std::vector<std::string> columns;
  std::vector<std::vector<Value>> rows;
};

// Rows as a list of tuples, with the C API (pybind11's accessors cost more
// than the query on a small stage).
py::object toRows(const SqlResult& r) {
  PyObject* list = PyList_New(static_cast<Py_ssize_t>(r.rows.size()));
  if (!list) throw py::error_already_set();
  py::object out = py::reinterpret_steal<py::object>(list);
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const auto& row = r.rows[i];
    PyObject* t = PyTuple_New(static_cast<Py_ssize_t>(row.size()));
    if (!t) throw py::error_already_set();
    PyList_SET_ITEM(list, static_cast<Py_ssize_t>(i), t);
    for (std::size_t c = 0; c < row.size(); ++c) {
      const Value& v = row[c];
      PyObject* o = nullptr;
      switch (v.index()) {
        case 1:
          o = PyLong_FromLongLong(std::get<1>(v));
          break;
        case 2:
          o = PyFloat_FromDouble(std::get<2>(v));
          break;
        case 3: {
          const auto& str = std::get<3>(v);
          o = PyUnicode_DecodeUTF8(str.data(), static_cast<Py_ssize_t>(str.size()), "replace");
          break;
        }
        case 4: {
          const auto& b = std::get<4>(v).bytes;
          o = PyBytes_FromStringAndSize(b.data(), static_cast<Py_ssize_t>(b.size()));
          break;
        }
        default:
          o = Py_NewRef(Py_None);
      }
      if (!o) throw py::error_already_set();
      PyTuple_SET_ITEM(t, static_cast<Py_ssize_t>(c), o);
    }
  }
  return out;
}

struct Params {
  std::vector<Value> positional;
  std::vector<std::pair<std::string, Value>> named;
};

Params toParams(const py::handle& params) {
  Params p;
  if (params.is_none()) return p;
  if (py::isinstance<py::dict>(params)) {
    std::size_t i = 0;
    for (auto [k, v] : params.cast<py::dict>())
      p.named.emplace_back(py::str(k).cast<std::string>(), toValue(v, i++));
    return p;
  }
  if (py::isinstance<py::str>(params) || !py::isinstance<py::sequence>(params))
    throw Error(Code::kInvalidArgument,
                "sql: params must be a sequence (for ?) or a dict (for :name)");
  std::size_t i = 0;
  for (auto v : params.cast<py::sequence>()) p.positional.push_back(toValue(v, i++));
  return p;
}

void bindValue(storage::Statement& st, int i, const Value& v) {
  switch (v.index()) {
    case 1:
      st.bind(i, std::get<1>(v));
      break;
    case 2:
      st.bind(i, std::get<2>(v));
      break;
    case 3:
      st.bind(i, std::string_view(std::get<3>(v)));
      break;
    case 4: {
      const auto& b = std::get<4>(v).bytes;
      st.bindBlob(i, b.data(), static_cast<int>(b.size()));
      break;
    }
    default:
      st.bindNull(i);
  }
}

bool onlySpace(std::string_view s) {
  // Whitespace, ';' and comments after the statement.
  std::size_t i = 0;
  while (i < s.size()) {
    if (std::isspace(static_cast<unsigned char>(s[i])) || s[i] == ';') {
      ++i;
    } else if (s.substr(i, 2) == "--") {
      while (i < s.size() && s[i] != '\n') ++i;
    } else if (s.substr(i, 2) == "/*") {
      auto e = s.find("*/", i + 2);
      i = e == std::string_view::npos ? s.size() : e + 2;
    } else {
      return false;
    }
  }
  return true;
}

}  // namespace

// The newest kSize statements of Store.sql, prepared once: preparing a query
// over a virtual table costs about as much as running it on a small stage.
// Keyed by text and mode: a statement prepared under the read-only policy is
// reused only by read-only calls (the authorizer runs when a statement is
// prepared, and again if SQLite re-prepares it after a schema change, which
// happens inside the call's guard).
struct SqlCache {
  static constexpr std::size_t kSize = 16;
  explicit SqlCache(sqlite3* db) : policy(db) {}
  query::ReadOnlyPolicy::Switch policy;  // declared first: outlives the statements
  struct Entry {
    std::string key;  // the statement text (the Statement's rest() points into it) + mode
    std::unique_ptr<storage::Statement> st;
  };
  std::list<Entry> entries;  // most recently used first

  storage::Statement& get(const storage::Connection& conn, const std::string& sql, bool write) {
    std::string key = sql;
    key.push_back(write ? 'w' : 'r');
    for (auto it = entries.begin(); it != entries.end(); ++it)
      if (it->key == key) {
        entries.splice(entries.begin(), entries, it);
        entries.front().st->reset();
        return *entries.front().st;
      }
    Entry e{std::move(key), nullptr};
    e.st =
        std::make_unique<storage::Statement>(conn, std::string_view(e.key).substr(0, sql.size()));
    if (!onlySpace(e.st->rest()))
      throw Error(Code::kInvalidArgument,
                  "sql: one statement per call (text follows the first statement)");
    entries.push_front(std::move(e));
    if (entries.size() > kSize) entries.pop_back();
    return *entries.front().st;
  }
};

namespace {

SqlResult runSql(PyStore& ps, const std::string& sql, const Params& params, bool write,
                 std::int64_t max_rows) {
  auto& conn = ps.get().connection();
  sqlite3* db = conn.handle();
  if (!ps.sql_cache) ps.sql_cache = std::make_shared<SqlCache>(db);
  struct Enforce {
    query::ReadOnlyPolicy::Switch& p;
    Enforce(query::ReadOnlyPolicy::Switch& s, bool on) : p(s) { p.enforce(on); }
    ~Enforce() { p.enforce(false); }
  } enforce(ps.sql_cache->policy, !write);
  SqlResult r;
  try {
    storage::Statement& st = ps.sql_cache->get(conn, sql, write);
    struct ResetAfter {
      storage::Statement& st;
      ~ResetAfter() { sqlite3_reset(st.handle()); }
    } reset_after{st};
    const int n = sqlite3_bind_parameter_count(st.handle());
    if (!params.named.empty()) {
      for (const auto& [name, v] : params.named) {
        int idx = 0;
        for (const char* prefix : {":", "@", "$"}) {
          idx = sqlite3_bind_parameter_index(st.handle(), (prefix + name).c_str());
          if (idx) break;
        }
        if (!idx)
          throw Error(Code::kInvalidArgument,
                      fmt::format("sql: no parameter :{} in the statement", name));
        bindValue(st, idx, v);
      }
    } else {
      if (static_cast<int>(params.positional.size()) != n)
        throw Error(Code::kInvalidArgument,
                    fmt::format("sql: the statement has {} parameters, {} were given", n,
                                params.positional.size()));
      for (int i = 0; i < n; ++i) bindValue(st, i + 1, params.positional[i]);
    }
    const int cols = sqlite3_column_count(st.handle());
    for (int c = 0; c < cols; ++c) r.columns.emplace_back(sqlite3_column_name(st.handle(), c));
    while (st.step()) {
      if (max_rows >= 0 && static_cast<std::int64_t>(r.rows.size()) >= max_rows)
        throw Error(Code::kTooLarge,
                    fmt::format("sql: more than max_rows={} rows (pass a larger max_rows, or "
                                "LIMIT the query)",
                                max_rows));
      std::vector<Value> row;
      row.reserve(cols);
      for (int c = 0; c < cols; ++c) {
        switch (sqlite3_column_type(st.handle(), c)) {
          case SQLITE_INTEGER:
            row.emplace_back(st.integer(c));
            break;
          case SQLITE_FLOAT:
            row.emplace_back(st.real(c));
            break;
          case SQLITE_TEXT:
            row.emplace_back(st.text(c));
            break;
          case SQLITE_BLOB: {
            const char* b = static_cast<const char*>(st.blob(c));
            row.emplace_back(Blob{std::string(b, b + st.bytes(c))});
            break;
          }
          default:
            row.emplace_back(std::monostate{});
        }
      }
      r.rows.push_back(std::move(row));
    }
  } catch (const Error& e) {
    if (e.code() == Code::kInvalidArgument || e.code() == Code::kTooLarge) throw;
    if (!write) throw query::policyError(db, sqlite3_extended_errcode(db), e);
    throw;
  }
  return r;
}

// ---- scenes and episodes ------------------------------------------------------------

// A scene named by the caller: its name or its id (read under the GIL, resolved
// with the store's mutex held: never lock the mutex holding the GIL).
struct SceneRef {
  std::optional<std::string> name;
  SceneId id = 0;
};

SceneRef sceneRef(const py::handle& h) {
  if (py::isinstance<py::str>(h)) return {h.cast<std::string>(), 0};
  return {std::nullopt, h.cast<SceneId>()};
}

SceneId resolve(storage::Store& s, const SceneRef& r) {
  if (r.name) {
    auto id = s.findScene(*r.name);
    if (!id) throw Error(Code::kNotFound, fmt::format("no scene named '{}'", *r.name));
    return *id;
  }
  if (!s.hasScene(r.id)) throw Error(Code::kNotFound, fmt::format("no scene with id {}", r.id));
  return r.id;
}

// A blueprint given as a SceneGraph, a GRID file path (str / os.PathLike) or
// the file's JSON text (a str starting with '{').
engine::SceneGraph toBlueprint(const py::handle& h) {
  if (py::isinstance<engine::SceneGraph>(h)) return h.cast<engine::SceneGraph>();
  if (auto src = jsonSource(h)) return engine::grid::parseSceneGraph(src->first, src->second);
  throw Error(Code::kInvalidArgument,
              "blueprint must be a SceneGraph, a file path or GRID JSON text");
}

}  // namespace

std::optional<std::pair<std::string, std::string>> jsonSource(const py::handle& h) {
  const bool is_str = py::isinstance<py::str>(h);
  if (is_str) {
    auto s = h.cast<std::string>();
    auto first = s.find_first_not_of(" \t\r\n");
    if (first != std::string::npos && s[first] == '{')
      return std::make_pair(s, std::string("<json>"));
  }
  if (!is_str && !py::isinstance(h, py::module_::import("os").attr("PathLike")))
    return std::nullopt;
  const std::string p = fsPath(h);
  return std::make_pair(engine::grid::readFile(p), p);
}

namespace {

PyEpisode episodeOf(const std::shared_ptr<PyStore>& s, EpisodeId id) {
  withStore(*s, [&](storage::Store& st) {
    if (!st.hasEpisode(id)) throw Error(Code::kNotFound, fmt::format("no episode {}", id));
    return 0;
  });
  return PyEpisode{s, id};
}

// ---- the plan_step SQL function's hook, set from Python ------------------------------

PyObject* g_plan_hook = nullptr;  // a callable, owned (never freed at exit)

void setPlanHook(py::object fn) {
  if (g_plan_hook) Py_DECREF(g_plan_hook);
  g_plan_hook = nullptr;
  if (fn.is_none()) {
    query::setPlanStepHook({});
    return;
  }
  g_plan_hook = fn.release().ptr();
  query::setPlanStepHook([](const query::PlanRequest& r) -> std::string {
    py::gil_scoped_acquire gil;
    if (!g_plan_hook) throw Error(Code::kModel, "planner not available");
    try {
      py::object out = py::reinterpret_borrow<py::object>(g_plan_hook)(
          r.episode, r.stage, r.profile, r.instruction, *r.world);
      return out.cast<std::string>();
    } catch (py::error_already_set& e) {
      throw Error(Code::kModel, e.what());
    }
  });
}

}  // namespace

void bindStore(py::module_& m) {
  py::class_<storage::SceneInfo>(m, "SceneInfo")
      .def_readonly("id", &storage::SceneInfo::id)
      .def_readonly("name", &storage::SceneInfo::name)
      .def_readonly("grid_number", &storage::SceneInfo::grid_number)
      .def_readonly("nodes", &storage::SceneInfo::nodes)
      .def_readonly("tasks", &storage::SceneInfo::tasks)
      .def_readonly("episodes", &storage::SceneInfo::episodes)
      .def("__repr__", [](const storage::SceneInfo& s) {
        return fmt::format("SceneInfo({}, '{}', {} nodes)", s.id, s.name, s.nodes);
      });
  py::class_<storage::TaskInfo>(m, "TaskInfo")
      .def_readonly("id", &storage::TaskInfo::id)
      .def_readonly("scene", &storage::TaskInfo::scene)
      .def_readonly("task", &storage::TaskInfo::task);
  py::class_<storage::EpisodeInfo>(m, "EpisodeInfo")
      .def_readonly("id", &storage::EpisodeInfo::id)
      .def_readonly("scene", &storage::EpisodeInfo::scene)
      .def_readonly("task", &storage::EpisodeInfo::task)
      .def_readonly("instruction", &storage::EpisodeInfo::instruction)
      .def_readonly("origin", &storage::EpisodeInfo::origin)
      .def_readonly("profile", &storage::EpisodeInfo::profile)
      .def_readonly("finished", &storage::EpisodeInfo::finished)
      .def_readonly("latest", &storage::EpisodeInfo::latest)
      .def("__repr__", [](const storage::EpisodeInfo& e) {
        return fmt::format("EpisodeInfo({}, scene={}, latest={}, finished={})", e.id, e.scene,
                           e.latest, e.finished ? "True" : "False");
      });
  py::class_<storage::StageInfo>(m, "StageInfo",
                                 "A stage of an episode: its index, its cause ('initial', "
                                 "'subtask', 'observation') and the subtask executed at it.")
      .def_readonly("stage", &storage::StageInfo::stage)
      .def_property_readonly(
          "cause",
          [](const storage::StageInfo& s) { return std::string(storage::causeName(s.cause)); })
      .def_readonly("subtask", &storage::StageInfo::subtask)
      .def("__repr__", [](const storage::StageInfo& s) {
        return fmt::format("StageInfo({}, {}{})", s.stage, storage::causeName(s.cause),
                           s.subtask ? ", '" + s.subtask->str() + "'" : std::string());
      });
  py::class_<storage::ApplyResult>(m, "ApplyResult",
                                   "What Episode.apply wrote: the stage, the ChangeSet, "
                                   "whether the episode is now finished.")
      .def_readonly("stage", &storage::ApplyResult::stage)
      .def_readonly("changes", &storage::ApplyResult::changes)
      .def_readonly("finished", &storage::ApplyResult::finished)
      .def("__repr__", [](const storage::ApplyResult& r) {
        return fmt::format("ApplyResult(stage={}, finished={})", r.stage,
                           r.finished ? "True" : "False");
      });
  py::class_<storage::ImportReport>(m, "ImportReport")
      .def_readonly("scenes", &storage::ImportReport::scenes)
      .def_readonly("tasks", &storage::ImportReport::tasks)
      .def_readonly("stages", &storage::ImportReport::stages)
      .def_readonly("anomalies", &storage::ImportReport::anomalies)
      .def_readonly("files", &storage::ImportReport::files)
      .def_readonly("json_bytes", &storage::ImportReport::json_bytes)
      .def("__repr__", [](const storage::ImportReport& r) {
        return fmt::format("ImportReport(scenes={}, tasks={}, stages={})", r.scenes, r.tasks,
                           r.stages);
      });
  py::class_<storage::ExportReport>(m, "ExportReport")
      .def_readonly("files", &storage::ExportReport::files)
      .def_readonly("bytes", &storage::ExportReport::bytes);

  // Declared before Episode, whose signatures name it.
  py::class_<PyStore, std::shared_ptr<PyStore>> store(m, "Store",
                                                      "A versioned scene-graph database (SQLite).  "
                                                      "Open with sgdb.open().  Every write is one "
                                                      "transaction: a failed call writes nothing.");
  py::class_<PyEpisode>(m, "Episode",
                        "One episode (a task being carried out) of a Store: its stages are "
                        "versions of the world.  Holds its Store open.")
      .def_readonly("id", &PyEpisode::id)
      .def_property_readonly("store", [](const PyEpisode& e) { return e.store; })
      .def(
          "info",
          [](PyEpisode& e) {
            return withStore(*e.store, [&](storage::Store& s) { return s.episode(e.id); });
          },
          "Everything about the episode in one read (EpisodeInfo).")
      .def_property_readonly(
          "scene",
          [](PyEpisode& e) {
            return withStore(*e.store, [&](storage::Store& s) { return s.episode(e.id).scene; });
          },
          "The id of the episode's scene.")
      .def_property_readonly(
          "task",
          [](PyEpisode& e) {
            return withStore(*e.store, [&](storage::Store& s) { return s.episode(e.id).task; });
          })
      .def_property_readonly("instruction",
                             [](PyEpisode& e) {
                               return withStore(*e.store, [&](storage::Store& s) {
                                 return s.episode(e.id).instruction;
                               });
                             })
      .def_property_readonly(
          "origin",
          [](PyEpisode& e) {
            return withStore(*e.store, [&](storage::Store& s) { return s.episode(e.id).origin; });
          })
      .def_property_readonly(
          "profile",
          [](PyEpisode& e) {
            return withStore(*e.store, [&](storage::Store& s) { return s.episode(e.id).profile; });
          })
      .def_property_readonly(
          "finished",
          [](PyEpisode& e) {
            return withStore(*e.store, [&](storage::Store& s) { return s.episode(e.id).finished; });
          })
      .def_property_readonly(
          "latest",
          [](PyEpisode& e) {
            return withStore(*e.store, [&](storage::Store& s) { return s.latestStage(e.id); });
          },
          "The index of the newest stage.")
      .def(
          "stages",
          [](PyEpisode& e, std::optional<engine::StageIndex> first,
             std::optional<engine::StageIndex> last) {
            return withStore(*e.store, [&](storage::Store& s) {
              if (!first && !last) return s.stages(e.id);
              return s.stages(e.id, first.value_or(0),
                              last.value_or(std::numeric_limits<engine::StageIndex>::max()));
            });
          },
          py::arg("first") = py::none(), py::arg("last") = py::none(),
          "StageInfo of stages first..last (inclusive; default all).")
      .def(
          "stage",
          [](PyEpisode& e, engine::StageIndex stage) {
            return withStore(*e.store, [&](storage::Store& s) { return s.snapshot(e.id, stage); });
          },
          py::arg("stage"), "The World of a stage, exactly as it was; raises NotFoundError.")
      .def(
          "current",
          [](PyEpisode& e) {
            return withStore(*e.store, [&](storage::Store& s) { return s.current(e.id); });
          },
          "The World of the newest stage.")
      .def(
          "apply",
          [](PyEpisode& e, const py::handle& subtask, bool check) {
            engine::Subtask st = py::isinstance<py::str>(subtask)
                                     ? engine::Subtask::parse(subtask.cast<std::string>())
                                     : subtask.cast<engine::Subtask>();
            return withStore(*e.store, [&](storage::Store& s) {
              return s.applySubtask(e.id, st, engine::ApplyOptions{.check_preconditions = check});
            });
          },
          py::arg("subtask"), py::arg("check") = true,
          "Checks the subtask ('pick teacup 3' or a Subtask) against the newest stage "
          "and writes the next stage, in one transaction.  Raises PreconditionError "
          "(nothing written) naming every violated precondition.")
      .def(
          "observe",
          [](PyEpisode& e, const engine::World& w) {
            return withStore(*e.store, [&](storage::Store& s) { return s.observe(e.id, w); });
          },
          py::arg("world"),
          "Writes an observed world (a person moved something) as a new stage; "
          "returns its index.")
      .def(
          "diff",
          [](PyEpisode& e, engine::StageIndex a, std::optional<engine::StageIndex> b) {
            auto [wa, wb] = withStore(*e.store, [&](storage::Store& s) {
              return std::make_pair(s.snapshot(e.id, a),
                                    s.snapshot(e.id, b ? *b : s.latestStage(e.id)));
            });
            return engine::diffWorlds(wa, wb);
          },
          py::arg("a"), py::arg("b") = py::none(),
          "The ChangeSet from stage a to stage b (default: the newest).")
      .def(
          "set_goal",
          [](PyEpisode& e, const py::handle& goal, std::optional<engine::StageIndex> stage,
             const std::string& source) {
            std::optional<engine::Goal> g;
            std::string text;
            if (py::isinstance<engine::Goal>(goal))
              g = goal.cast<engine::Goal>();
            else if (py::isinstance<py::str>(goal))
              text = goal.cast<std::string>();
            else
              text = py::module_::import("json").attr("dumps")(goal).cast<std::string>();
            withStore(*e.store, [&](storage::Store& s) {
              if (!g) {
                const engine::World ref = s.snapshot(e.id, stage ? *stage : s.latestStage(e.id));
                g = engine::Goal::fromJson(text, &ref);  // labels checked against the stage
              }
              s.setGoal(e.id, *g, stage, source);
              return 0;
            });
          },
          py::arg("goal"), py::arg("stage") = py::none(), py::arg("source") = "caller",
          "Stores the episode's goal (a Goal, goal JSON text or a dict) over the node ids of "
          "`stage` (default: the newest); SQL shows it as goal_of(episode).")
      .def(
          "goal",
          [](PyEpisode& e) -> py::object {
            auto g = withStore(*e.store, [&](storage::Store& s) { return s.goal(e.id); });
            if (!g) return py::none();
            return py::make_tuple(g->goal, g->stage, g->source);
          },
          "(Goal, reference stage, source), or None without a goal.")
      .def("clear_goal",
           [](PyEpisode& e) {
             withStore(*e.store, [&](storage::Store& s) {
               s.clearGoal(e.id);
               return 0;
             });
           })
      .def("__repr__", [](PyEpisode& e) { return fmt::format("Episode({})", e.id); })
      .def("__eq__", [](const PyEpisode& a,
                        const PyEpisode& b) { return a.store == b.store && a.id == b.id; })
      .def("__hash__", [](const PyEpisode& e) {
        return py::hash(py::make_tuple(reinterpret_cast<std::uintptr_t>(e.store.get()), e.id));
      });

  store.def_property_readonly("path", [](const PyStore& s) { return s.path; })
      .def_property_readonly("read_only", [](const PyStore& s) { return s.read_only; })
      .def_property_readonly("closed", [](const PyStore& s) { return !s.store; })
      .def_property_readonly("schema_version",
                             [](PyStore& s) {
                               return withStore(
                                   s, [](storage::Store& st) { return st.schemaVersion(); });
                             })
      .def(
          "close",
          [](PyStore& s) {
            py::gil_scoped_release nogil;
            std::lock_guard<std::recursive_mutex> lock(s.mu);
            s.sql_cache.reset();
            s.store.reset();
          },
          "Closes the database (later calls raise InvalidArgumentError).")
      .def("__enter__", [](std::shared_ptr<PyStore> s) { return s; })
      .def("__exit__",
           [](PyStore& s, py::args) {
             py::gil_scoped_release nogil;
             std::lock_guard<std::recursive_mutex> lock(s.mu);
             s.sql_cache.reset();
             s.store.reset();
           })
      .def(
          "scenes",
          [](PyStore& s) { return withStore(s, [](storage::Store& st) { return st.scenes(); }); },
          "SceneInfo of every scene.")
      .def(
          "scene",
          [](PyStore& s, const py::handle& which) {
            auto ref = sceneRef(which);
            return withStore(s, [&](storage::Store& st) {
              const SceneId id = resolve(st, ref);
              for (auto& i : st.scenes())
                if (i.id == id) return i;
              throw Error(Code::kNotFound, fmt::format("no scene with id {}", id));
            });
          },
          py::arg("scene"), "SceneInfo of a scene given by name or id; raises NotFoundError.")
      .def(
          "add_scene",
          [](PyStore& s, const std::string& name, const py::handle& blueprint,
             std::optional<int> grid_number) {
            auto g = toBlueprint(blueprint);
            return withStore(s, [&](storage::Store& st) {
              auto id = st.createScene(name, g, grid_number);
              for (auto& i : st.scenes())
                if (i.id == id) return i;
              throw Error(Code::kInternal, "add_scene: scene not found after creating it");
            });
          },
          py::arg("name"), py::arg("blueprint"), py::arg("grid_number") = py::none(),
          "Stores a blueprint (a SceneGraph, a GRID scene-graph file path or its JSON "
          "text) as scene `name`; returns its SceneInfo.")
      .def(
          "blueprint",
          [](PyStore& s, const py::handle& which) {
            auto ref = sceneRef(which);
            return withStore(s, [&](storage::Store& st) { return st.blueprint(resolve(st, ref)); });
          },
          py::arg("scene"), "The blueprint SceneGraph of a scene (name or id).")
      .def(
          "tasks",
          [](PyStore& s, const py::handle& which) {
            auto ref = sceneRef(which);
            return withStore(s, [&](storage::Store& st) { return st.tasks(resolve(st, ref)); });
          },
          py::arg("scene"), "The dataset tasks of a scene (TaskInfo).")
      .def(
          "new_episode",
          [](std::shared_ptr<PyStore> s, const py::handle& scene, const std::string& instruction,
             std::optional<engine::NodeId> near, std::optional<engine::NodeId> holding,
             std::optional<engine::World> world, std::optional<storage::TaskId> task,
             const std::string& origin, const std::string& profile) {
            auto ref = sceneRef(scene);
            auto id = withStore(*s, [&](storage::Store& st) {
              const SceneId sc = resolve(st, ref);
              engine::World w =
                  world ? *world : engine::startWorld(st.blueprint(sc), near, holding);
              return st.createEpisode({.scene = sc,
                                       .task = task,
                                       .instruction = instruction,
                                       .origin = origin,
                                       .profile = profile},
                                      w);
            });
            return PyEpisode{s, id};
          },
          py::arg("scene"), py::arg("instruction") = "", py::kw_only(),
          py::arg("near") = py::none(), py::arg("holding") = py::none(),
          py::arg("world") = py::none(), py::arg("task") = py::none(), py::arg("origin") = "api",
          py::arg("profile") = "grid",
          "Starts an episode of a scene (name or id) at `world`, or at the blueprint with "
          "the robot near node `near` (and holding node `holding`).")
      .def(
          "episode", [](std::shared_ptr<PyStore> s, EpisodeId id) { return episodeOf(s, id); },
          py::arg("id"), "The episode with this id; raises NotFoundError.")
      .def(
          "episodes",
          [](std::shared_ptr<PyStore> s, const py::handle& scene) {
            std::optional<SceneRef> ref;
            if (!scene.is_none()) ref = sceneRef(scene);
            auto infos = withStore(*s, [&](storage::Store& st) {
              std::optional<SceneId> sc;
              if (ref) sc = resolve(st, *ref);
              return st.episodes(sc);
            });
            std::vector<PyEpisode> out;
            for (auto& i : infos) out.push_back(PyEpisode{s, i.id});
            return out;
          },
          py::arg("scene") = py::none(), "Every episode (of one scene: name or id).")
      .def(
          "import_grid",
          [](PyStore& s, const py::handle& dir, int threads) {
            auto path = fsPath(dir);
            return withStore(s, [&](storage::Store& st) {
              return storage::importGrid(st, path, {.threads = threads});
            });
          },
          py::arg("dir"), py::arg("threads") = 0,
          "Imports a GRID-layout directory (every scene, task and stage) in one "
          "transaction: on any error nothing is written.  Releases the GIL.")
      .def(
          "export_grid",
          [](PyStore& s, const py::handle& out, const py::handle& scene,
             std::optional<EpisodeId> episode, std::optional<engine::StageIndex> stage) {
            auto path = fsPath(out);
            std::optional<SceneRef> ref;
            if (!scene.is_none()) ref = sceneRef(scene);
            return withStore(s, [&](storage::Store& st) {
              storage::ExportOptions o;
              if (ref) o.scene = resolve(st, *ref);
              o.episode = episode;
              o.stage = stage;
              return storage::exportGrid(st, path, o);
            });
          },
          py::arg("out"), py::arg("scene") = py::none(), py::arg("episode") = py::none(),
          py::arg("stage") = py::none(), "Writes the GRID layout under `out`.")
      .def(
          "_sql",
          [](PyStore& s, const std::string& sql, const py::handle& params, bool write,
             std::int64_t max_rows) {
            Params p = toParams(params);
            if (write && s.read_only)
              throw Error(Code::kReadOnly, fmt::format("{}: opened read-only", s.path));
            SqlResult r =
                withStore(s, [&](storage::Store&) { return runSql(s, sql, p, write, max_rows); });
            return py::make_tuple(r.columns, toRows(r));
          },
          py::arg("sql"), py::arg("params") = py::none(), py::arg("write") = false,
          py::arg("max_rows") = -1);

  bindDsg(m, store);

  m.def(
      "_open",
      [](const std::string& path, bool read_only, bool create, int busy_timeout_ms, bool durable) {
        auto s = std::make_shared<PyStore>();
        s->path = path;
        s->read_only = read_only;
        storage::Options o;
        o.read_only = read_only;
        o.create_if_missing = create;
        o.busy_timeout_ms = busy_timeout_ms;
        o.durable = durable;
        {
          py::gil_scoped_release nogil;
          s->store = storage::Store::open(path, o);
          query::registerFunctions(s->store->connection().handle());
        }
        return s;
      },
      py::arg("path"), py::arg("read_only") = false, py::arg("create") = true,
      py::arg("busy_timeout_ms") = 5000, py::arg("durable") = false);
  m.def("_set_plan_step_hook", &setPlanHook, py::arg("fn"));
}

}  // namespace sgdb::python
