"""The type stubs (python/sgdb/*.pyi) against the imported package.

Every class, function, method, property and attribute a stub declares must
exist at run time with the same kind (static method, class method, property
read-only or writable, plain attribute), the same base classes, and the same
parameter names with the same defaults present; and every public name of the
runtime module and classes must be in the stub (nothing left out).

Parameter lists of the C++ classes are read from pybind11's signature line,
the first line of each function's __doc__ ("name(self: T, a: int = 0) -> R").

    pytest tests/python/test_stubs.py
    python3 tests/python/test_stubs.py [python/sgdb/__init__.pyi ...]   # as a script
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
import os
import pathlib
import re
import sys

import pytest

import sgdb

SOURCE = pathlib.Path(os.environ.get("SGDB_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
STUBS = {
    "sgdb": SOURCE / "python" / "sgdb" / "__init__.pyi",
    "sgdb.datasets": SOURCE / "python" / "sgdb" / "datasets.pyi",
}

# Stub names that are not attributes of their module at run time, and where
# they live instead.  The result types of sgdb.Planner come from sgdb._planner
# (through sgdb._planner_api); Episode.info()'s type is not re-exported.
ELSEWHERE: dict = {}
# What needs sgdb._planner (LibTorch): skipped when the build has no planner.
PLANNER_NAMES = {"Planner", "Prediction", "LoopResult", "LoopStep", "StepResult"}

# Runtime attributes that a stub need not list: Python's and pybind11's own.
_IGNORED_MEMBERS = {"__module__", "__doc__", "__dict__", "__weakref__", "__annotations__",
                    "__dataclass_fields__", "__dataclass_params__", "__match_args__",
                    "__init__", "__repr__", "__str__", "__hash__", "__eq__", "__ne__",
                    "__getstate__", "__setstate__", "__reduce__", "__new__", "__qualname__",
                    "__orig_bases__", "__parameters__"}


# ---- reading a stub ----------------------------------------------------------------


@dataclasses.dataclass
class StubFunc:
    name: str
    overloads: list  # of ast.arguments, one per def (several with @overload)
    kind: str  # "function", "staticmethod", "classmethod", "property"
    setter: bool = False


@dataclasses.dataclass
class StubClass:
    name: str
    bases: list
    funcs: dict
    attrs: set  # annotated names (writable attributes, or dataclass fields)
    dataclass: bool


def _decorators(node):
    out = set()
    for d in node.decorator_list:
        if isinstance(d, ast.Name):
            out.add(d.id)
        elif isinstance(d, ast.Attribute):
            out.add(d.attr if d.attr != "setter" else "setter")
    return out


def _read_body(body):
    funcs: dict[str, StubFunc] = {}
    attrs: set[str] = set()
    for node in body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            decs = _decorators(node)
            if "setter" in decs:
                funcs[node.name].setter = True
                continue
            kind = ("property" if "property" in decs else "staticmethod" if "staticmethod" in decs
                    else "classmethod" if "classmethod" in decs else "function")
            if node.name in funcs:
                funcs[node.name].overloads.append(node.args)
            else:
                funcs[node.name] = StubFunc(node.name, [node.args], kind)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            attrs.add(node.target.id)
        elif isinstance(node, ast.Assign):
            attrs.update(t.id for t in node.targets if isinstance(t, ast.Name))
    return funcs, attrs


def read_stub(path):
    """(classes, functions, attributes, imported names, __all__) of a .pyi file."""
    tree = ast.parse(pathlib.Path(path).read_text(encoding="utf-8"), str(path))
    classes: dict[str, StubClass] = {}
    imported: set[str] = set()
    all_names = None
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            funcs, attrs = _read_body(node.body)
            classes[node.name] = StubClass(node.name, [ast.unparse(b) for b in node.bases], funcs,
                                           attrs, "dataclass" in _decorators(node))
        elif isinstance(node, ast.ImportFrom) and node.level == 1:
            # `from . import x as x` re-exports x (the stub convention)
            imported.update(a.name for a in node.names if a.asname == a.name)
        elif (isinstance(node, ast.Assign) and len(node.targets) == 1
              and isinstance(node.targets[0], ast.Name) and node.targets[0].id == "__all__"):
            all_names = ast.literal_eval(node.value)
    funcs, attrs = _read_body([n for n in tree.body if not isinstance(n, ast.ClassDef)])
    attrs.discard("__all__")
    return classes, funcs, attrs, imported, all_names


def public(name):
    return not name.startswith("_") or (name.startswith("__") and name.endswith("__"))


# ---- parameters at run time --------------------------------------------------------


def _split_top(text):
    """Splits a pybind11 parameter list at its top-level commas."""
    parts, depth, quote, cur = [], 0, None, ""
    for ch in text:
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "([{<":
            depth += 1
        elif ch in ")]}>":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(cur.strip())
            cur = ""
            continue
        cur += ch
    if cur.strip():
        parts.append(cur.strip())
    return parts


def runtime_params(func, name):
    """[(name, has_default, kind)] of a runtime function, self/cls left out;
    kind is "pos" (positional or keyword), "posonly", "kwonly", "var" or "varkw".
    None when the signature cannot be read."""
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):
        sig = None
    if sig is not None:
        kinds = {inspect.Parameter.POSITIONAL_ONLY: "posonly",
                 inspect.Parameter.POSITIONAL_OR_KEYWORD: "pos",
                 inspect.Parameter.KEYWORD_ONLY: "kwonly",
                 inspect.Parameter.VAR_POSITIONAL: "var",
                 inspect.Parameter.VAR_KEYWORD: "varkw"}
        params = [(p.name, p.default is not inspect.Parameter.empty, kinds[p.kind])
                  for p in sig.parameters.values()]
        if params and params[0][0] in ("self", "cls") and not isinstance(func, staticmethod):
            params = params[1:]
        return params
    doc = (getattr(func, "__doc__", None) or "").strip()
    m = re.match(rf"{re.escape(name)}\((.*)\)\s*->", doc.splitlines()[0] if doc else "")
    if not m:
        return None
    params, kwonly = [], False
    for part in _split_top(m.group(1)):
        if part == "*":
            kwonly = True
            continue
        if part.startswith("**"):
            params.append((part[2:].split(":")[0], False, "varkw"))
            continue
        if part.startswith("*"):
            params.append((part[1:].split(":")[0], False, "var"))
            continue
        pname = part.split(":")[0].split("=")[0].strip()
        has_default = "=" in part
        # pybind11 names an unnamed argument argN: it cannot be passed by keyword
        kind = "posonly" if re.fullmatch(r"arg\d+", pname) else "kwonly" if kwonly else "pos"
        params.append((pname, has_default, kind))
    if params and params[0][0] == "self":
        params = params[1:]
    return params


def stub_params(args, kind):
    """The same list for one stub def."""
    out = []
    for a in args.posonlyargs:
        out.append([a.arg, False, "posonly"])
    for a in args.args:
        out.append([a.arg, False, "pos"])
    positional = out
    for i, d in enumerate(reversed(args.defaults)):
        positional[len(positional) - 1 - i][1] = True
    if args.vararg:
        out.append([args.vararg.arg, False, "var"])
    for a, d in zip(args.kwonlyargs, args.kw_defaults):
        out.append([a.arg, d is not None, "kwonly"])
    if args.kwarg:
        out.append([args.kwarg.arg, False, "varkw"])
    params = [tuple(p) for p in out]
    if kind != "staticmethod" and params and params[0][0] in ("self", "cls"):
        params = params[1:]
    return params


def check_params(where, stub_overloads, runtime, kind):
    """Problems (strings) between a stub def (or its overloads) and the runtime."""
    if runtime is None:
        return []
    if len(stub_overloads) == 1:
        stub = stub_params(stub_overloads[0], kind)
        # pybind11 has no positional-only marker: argN there is one here
        norm = lambda ps: [(("#" if k == "posonly" else n), d, "pos" if k == "posonly" else k)
                           for n, d, k in ps]
        if norm(stub) != norm(runtime):
            return [f"{where}: stub parameters {stub} != runtime {runtime}"]
        return []
    # Overloads: each must use names the runtime has, and only default what it defaults.
    problems = []
    names = {n: d for n, d, k in runtime}
    for args in stub_overloads:
        for n, d, k in stub_params(args, kind):
            if k in ("var", "varkw"):
                continue
            if n not in names:
                problems.append(f"{where}: overload parameter {n!r} is not in the runtime's {runtime}")
            elif d and not names[n]:
                problems.append(f"{where}: overload gives {n!r} a default the runtime does not")
    return problems


# ---- the checks ------------------------------------------------------------------


def _runtime_kind(owner, name):
    for klass in inspect.getmro(owner) if inspect.isclass(owner) else [owner]:
        if name in getattr(klass, "__dict__", {}):
            raw = klass.__dict__[name]
            if isinstance(raw, staticmethod):
                return "staticmethod", raw
            if isinstance(raw, classmethod):
                return "classmethod", raw
            if isinstance(raw, property):
                return "property", raw
            if callable(raw):
                return "function", raw
            return "attribute", raw
    return None, None


def _set_in_init(cls, name):
    """Whether a Python class's __init__ assigns self.<name> (an instance attribute)."""
    init = cls.__dict__.get("__init__")
    try:
        source = inspect.getsource(init) if inspect.isfunction(init) else ""
    except (OSError, TypeError):
        return False
    return re.search(rf"\bself\.{re.escape(name)}\s*=", source) is not None


def _inherited(stub, classes):
    """The names a stub class declares itself or through its stub base classes."""
    names = set(stub.attrs) | set(stub.funcs)
    for b in stub.bases:
        if b in classes:
            names |= _inherited(classes[b], classes)
    return names


def check_class(modname, stub, cls, classes=None):
    problems = []
    where = f"{modname}.{stub.name}"
    # base classes, by name (builtins.TimeoutError is TimeoutError)
    stub_bases = [b.split(".")[-1] for b in stub.bases if b not in ("object",)]
    runtime_bases = [b.__name__ for b in cls.__bases__
                     if b.__name__ not in ("object", "pybind11_object")]
    if stub_bases != runtime_bases and stub.bases:
        problems.append(f"{where}: stub bases {stub_bases} != runtime {runtime_bases}")
    fields = {f.name for f in dataclasses.fields(cls)} if dataclasses.is_dataclass(cls) else set()
    if stub.dataclass != bool(fields):
        problems.append(f"{where}: dataclass in the stub {stub.dataclass}, at run time {bool(fields)}")
    for name in sorted(stub.attrs):
        if name in fields:
            continue
        kind, raw = _runtime_kind(cls, name)
        if kind is None:
            if not _set_in_init(cls, name):
                problems.append(f"{where}.{name}: in the stub, missing at run time")
        elif kind == "property" and raw.fset is None:
            problems.append(f"{where}.{name}: read-only at run time; the stub should use @property")
    for name, f in sorted(stub.funcs.items()):
        kind, raw = _runtime_kind(cls, name)
        if kind is None:
            problems.append(f"{where}.{name}: in the stub, missing at run time")
            continue
        if kind == "attribute" and raw is None:  # __hash__ = None
            problems.append(f"{where}.{name}: None at run time (declare `{name}: ClassVar[None]`)")
            continue
        if f.kind != kind:
            problems.append(f"{where}.{name}: a {f.kind} in the stub, a {kind} at run time")
            continue
        if kind == "property":
            if f.setter != (raw.fset is not None):
                problems.append(f"{where}.{name}: setter in the stub {f.setter}, at run time "
                                f"{raw.fset is not None}")
            continue
        func = getattr(cls, name)
        problems += check_params(f"{where}.{name}", f.overloads, runtime_params(func, name), kind)
    # nothing public left out of the stub
    declared = _inherited(stub, classes or {}) | fields
    for name, value in vars(cls).items():
        if public(name) and name not in declared and name not in _IGNORED_MEMBERS:
            problems.append(f"{where}.{name}: at run time, missing from the stub")
    return problems


def _resolve(modname, name):
    """The runtime object of a stub name, or None."""
    mod = importlib.import_module(modname)
    if hasattr(mod, name):
        return getattr(mod, name)
    other = ELSEWHERE.get((modname, name))
    if other is not None:
        return getattr(importlib.import_module(other), name, None)
    return None


def check_module(modname, path=None):
    """Every problem between the stub of module `modname` and the module."""
    path = path or STUBS[modname]
    classes, funcs, attrs, imported, all_names = read_stub(path)
    mod = importlib.import_module(modname)
    with_planner = sgdb.planner_available()
    problems = []
    if all_names is not None and sorted(all_names) != sorted(getattr(mod, "__all__", [])):
        problems.append(f"{modname}.__all__: stub {sorted(all_names)} != runtime "
                        f"{sorted(getattr(mod, '__all__', []))}")
    for name, stub in classes.items():
        if not public(name):
            continue  # stub-only helpers (_LoopOptions)
        if name in PLANNER_NAMES and not with_planner:
            continue
        cls = _resolve(modname, name)
        if cls is None:
            problems.append(f"{modname}.{name}: in the stub, missing at run time")
        elif not inspect.isclass(cls):
            problems.append(f"{modname}.{name}: a class in the stub, {type(cls).__name__} at run time")
        else:
            problems += check_class(modname, stub, cls, classes)
    for name, f in funcs.items():
        obj = _resolve(modname, name)
        if obj is None:
            problems.append(f"{modname}.{name}(): in the stub, missing at run time")
        elif not callable(obj):
            problems.append(f"{modname}.{name}(): not callable at run time")
        else:
            problems += check_params(f"{modname}.{name}", f.overloads, runtime_params(obj, name),
                                     "function")
    for name in attrs | imported:
        if public(name) and _resolve(modname, name) is None:
            problems.append(f"{modname}.{name}: in the stub, missing at run time")
    # every public runtime name is in the stub
    declared = set(classes) | set(funcs) | attrs | imported
    # (__all__, and what the module itself defines: not what it imports)
    runtime_names = set(getattr(mod, "__all__", [])) | {
        n for n, v in vars(mod).items()
        if public(n) and not n.startswith("__") and getattr(v, "__module__", None) == modname}
    for name in sorted(runtime_names - declared):
        problems.append(f"{modname}.{name}: at run time, missing from the stub")
    return problems


# ---- pytest ----------------------------------------------------------------------


def test_py_typed_marker():
    assert (SOURCE / "python" / "sgdb" / "py.typed").is_file()


@pytest.mark.parametrize("modname", sorted(STUBS))
def test_stub_matches_module(modname):
    if not STUBS[modname].is_file():
        pytest.fail(f"no stub at {STUBS[modname]}")
    problems = check_module(modname)
    assert not problems, "\n".join(problems)


def test_stub_planner_classes():
    """The planner's classes, checked only where the build has the planner."""
    if not sgdb.planner_available():
        pytest.skip("this build has no planner (sgdb._planner): its stub classes are not checked")
    classes, *_ = read_stub(STUBS["sgdb"])
    for name in PLANNER_NAMES:
        assert name in classes, f"sgdb.{name} is not in the stub"
        assert _resolve("sgdb", name) is not None


def test_checker_finds_mistakes(tmp_path):
    """The checker itself: a stub with a wrong name, a wrong parameter and a
    read-only attribute declared writable is refused on each count."""
    bad = tmp_path / "bad.pyi"
    bad.write_text(
        "class Node:\n"
        "    id: int\n"
        "    blank: bool\n"                       # read-only at run time
        "    def has_operation(self, operation: str) -> bool: ...\n"   # runtime: op
        "    def no_such_method(self) -> None: ...\n"
        "def open(path: str, read_only: bool = False) -> None: ...\n"  # runtime: keyword-only
        "def no_such_function() -> None: ...\n")
    text = "\n".join(check_module("sgdb", bad))
    for expected in ("Node.blank: read-only", "Node.has_operation: stub parameters",
                     "Node.no_such_method: in the stub, missing", "sgdb.open: stub parameters",
                     "no_such_function(): in the stub, missing", "Node.same_as: at run time, missing"):
        assert expected in text, f"{expected!r} not reported in:\n{text}"


if __name__ == "__main__":
    # As a script: check the stubs named on the command line (default: both).
    paths = [pathlib.Path(p) for p in sys.argv[1:]] or list(STUBS.values())
    names = {v.resolve(): k for k, v in STUBS.items()}
    failed = 0
    for p in paths:
        modname = names.get(p.resolve(), "sgdb.datasets" if p.stem == "datasets" else "sgdb")
        problems = check_module(modname, p)
        print(f"{p}: {'OK' if not problems else f'{len(problems)} problem(s)'}")
        for line in problems:
            print("  " + line)
        failed += bool(problems)
    sys.exit(1 if failed else 0)
