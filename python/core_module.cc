// sgdb._core: the torch-free part of the Python package (see python/sgdb/__init__.py
// for the public face).  Errors: every engine::Error becomes an instance of
// the sgdb.Error subclass of its code (sgdb.PreconditionError, ...), with the
// code name in the class attribute `code`.
#include <array>
#include <utility>

#include "python/bindings.h"

namespace sgdb::python {
namespace {

using engine::Code;

struct ErrorSpec {
  Code code;
  const char* name;
  PyObject* builtin;  // a second base class, or nullptr
  const char* doc;
};

constexpr int kCodeCount = static_cast<int>(Code::kInternal) + 1;
std::array<PyObject*, kCodeCount> g_classes{};
PyObject* g_base = nullptr;

}  // namespace

py::handle errorClass(Code code) {
  const int i = static_cast<int>(code);
  return (i >= 0 && i < kCodeCount && g_classes[i]) ? g_classes[i] : g_base;
}

void bindErrors(py::module_& m) {
  g_base = PyErr_NewExceptionWithDoc(
      "sgdb.Error",
      "Every error sgdb raises.  `code` names the kind (the C++ engine::Code), "
      "the message what is wrong and where.",
      PyExc_Exception, nullptr);
  py::setattr(g_base, "code", py::str("error"));
  m.add_object("Error", py::handle(g_base));
  const ErrorSpec specs[] = {
      {Code::kInvalidArgument, "InvalidArgumentError", PyExc_ValueError,
       "A bad argument (unknown episode, bad option value)."},
      {Code::kNotFound, "NotFoundError", PyExc_LookupError,
       "A named thing does not exist (file, scene, episode, stage, node)."},
      {Code::kBadInput, "BadInputError", PyExc_ValueError,
       "Malformed or inconsistent input data (JSON, dataset files)."},
      {Code::kPrecondition, "PreconditionError", nullptr,
       "A subtask's precondition fails in the current stage; nothing was written."},
      {Code::kSchema, "SchemaError", nullptr, "The database schema is unknown or newer."},
      {Code::kStorage, "StorageError", nullptr, "SQLite reported an error."},
      {Code::kReadOnly, "ReadOnlyError", nullptr,
       "The database or the statement may not write (opened read-only, or sql() "
       "without write=True)."},
      {Code::kFull, "FullError", nullptr, "Disk or database full."},
      {Code::kBusy, "BusyError", nullptr,
       "Another writer held the database past the busy timeout."},
      {Code::kModel, "ModelError", nullptr, "A planner, model or checkpoint problem."},
      {Code::kTooLarge, "TooLargeError", nullptr, "Over a stated limit."},
      {Code::kTimeout, "TimeoutError", PyExc_TimeoutError, "Ran past its time budget."},
      {Code::kInternal, "InternalError", nullptr, "A bug in sgdb."},
  };
  for (const auto& s : specs) {
    py::object bases = s.builtin
                           ? py::object(py::make_tuple(py::handle(g_base), py::handle(s.builtin)))
                           : py::object(py::reinterpret_borrow<py::object>(g_base));
    const std::string qual = std::string("sgdb.") + s.name;
    PyObject* cls = PyErr_NewExceptionWithDoc(qual.c_str(), s.doc, bases.ptr(), nullptr);
    if (!cls) throw py::error_already_set();
    py::setattr(cls, "code", py::str(std::string(engine::codeName(s.code))));
    g_classes[static_cast<int>(s.code)] = cls;
    m.add_object(s.name, py::handle(cls));
  }
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const engine::Error& e) {
      PyErr_SetString(errorClass(e.code()).ptr(), e.what());
    }
  });
}

}  // namespace sgdb::python

PYBIND11_MODULE(_core, m) {
  m.doc() = "sgdb's C++ core (store, worlds, SQL); use the `sgdb` package.";
  sgdb::python::bindErrors(m);
  sgdb::python::bindTypes(m);
  sgdb::python::bindGoals(m);
  sgdb::python::bindStore(m);
}
