// Shared pieces of the sgdb Python extension modules (python/*.cc).
// INTERNAL: not installed.
#pragma once

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>

#include "engine/error.h"
#include "storage/store.h"

namespace sgdb::python {

namespace py = pybind11;

// A Store as Python holds it: episodes keep it alive (shared_ptr), and one
// mutex serialises the threads that use it with the GIL released (a
// storage::Store is not thread-safe).  Lock order: release the GIL first,
// then take `mu` (never wait for `mu` holding the GIL).
struct SqlCache;  // python/core_store.cc: prepared statements of Store.sql

struct PyStore {
  std::unique_ptr<storage::Store> store;
  std::shared_ptr<SqlCache> sql_cache;  // declared after store: finalized before it closes
  std::recursive_mutex mu;              // recursive: a loop callback may read the store
  std::string path;
  bool read_only = false;

  storage::Store& get() {
    if (!store) throw engine::Error(engine::Code::kInvalidArgument, path + ": the store is closed");
    return *store;
  }
};

// Runs f(store) with the GIL released and the store's mutex held.  f must not
// touch Python objects.
template <class F>
auto withStore(PyStore& s, F&& f) {
  py::gil_scoped_release nogil;
  std::lock_guard<std::recursive_mutex> lock(s.mu);
  return f(s.get());
}

struct PyEpisode {
  std::shared_ptr<PyStore> store;
  storage::EpisodeId id = 0;
};

// A path given as str or os.PathLike.
inline std::string fsPath(const py::handle& h) {
  return py::module_::import("os").attr("fspath")(h).cast<std::string>();
}

// JSON given as a file path (str or os.PathLike) or as the text itself (a
// str starting with '{'): (text, where) for the readers' error messages;
// nullopt for any other argument.  A file is read with engine::grid::readFile
// (its checks and size limit).
std::optional<std::pair<std::string, std::string>> jsonSource(const py::handle& h);

// The Python exception class of an error code (sgdb.PreconditionError, ...).
py::handle errorClass(engine::Code code);

void bindErrors(py::module_& m);
void bindTypes(py::module_& m);
void bindStore(py::module_& m);
void bindGoals(py::module_& m);
void bindDsg(py::module_& m, py::class_<PyStore, std::shared_ptr<PyStore>>& store);

}  // namespace sgdb::python
