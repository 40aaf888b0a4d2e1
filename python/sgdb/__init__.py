"""sgdb: a versioned scene-graph database with a planning query engine for robots.

    import sgdb
    store = sgdb.open("world.db")
    store.import_grid("../shared/datasets/grid-mini")        # GRID layout, all or nothing
    ep = store.episodes()[0]
    world = ep.stage(0)                                       # any past stage, exactly
    rows = store.sql("SELECT label, room_label FROM scene_at(?, ?)", (ep.id, 0))
    ep2 = store.new_episode("home", "Take the teacup to the kitchen table", near=20)
    ep2.apply("move teacup 3")                                # sgdb.PreconditionError if not executable

    planner = sgdb.Planner.load()                             # loads LibTorch on first use
    result = planner.plan(ep2)                                # the closed loop, recorded as stages

Threads: calls that touch the database or the network release the GIL.  A
Store may be shared by threads (its calls then run one at a time); open one
Store per thread for parallel database work.  A Planner may be shared freely.
"""

from __future__ import annotations

import json as _json
import os as _os

from . import _core
from ._core import (  # noqa: F401  (re-exported)
    ACTIONS,
    ApplyResult,
    BadInputError,
    BusyError,
    ChangeSet,
    Edge,
    Episode,
    EpisodeInfo,
    Error,
    Goal,
    GoalTest,
    ExportReport,
    FullError,
    ImportReport,
    InternalError,
    InvalidArgumentError,
    ModelError,
    Node,
    NotFoundError,
    PreconditionError,
    ReadOnlyError,
    RobotGraph,
    SceneGraph,
    SceneInfo,
    SchemaError,
    StageInfo,
    StorageError,
    Store,
    Subtask,
    Task,
    TaskInfo,
    TimeoutError,
    TooLargeError,
    World,
    apply,
    diff,
    dsg_dump,
    dsg_load,
    goal_between,
    parse_tasks,
    start_world,
    violations,
)

__version__ = "0.1.0"

__all__ = [
    "open", "Store", "Episode", "EpisodeInfo", "World", "Goal", "GoalTest", "goal_between", "SceneGraph", "RobotGraph", "Node", "Edge",
    "Subtask", "Task", "ChangeSet", "StageInfo", "SceneInfo", "TaskInfo", "ApplyResult",
    "ImportReport", "ExportReport", "diff", "apply", "violations", "start_world",
    "parse_tasks", "dsg_load", "dsg_dump", "ACTIONS", "Planner", "Prediction", "LoopResult", "LoopStep", "StepResult", "datasets", "Error", "InvalidArgumentError",
    "NotFoundError", "BadInputError", "PreconditionError", "SchemaError", "StorageError",
    "ReadOnlyError", "FullError", "BusyError", "ModelError", "TooLargeError", "TimeoutError",
    "InternalError",
]


def open(path, *, read_only=False, create=True, busy_timeout_ms=5000, durable=False) -> Store:
    """Opens (creating and migrating it if needed) an sgdb database; ":memory:" works.

    read_only: open without writing (no schema creation or migration).
    create: create the file when it is missing (ignored when read_only).
    busy_timeout_ms: how long a writer waits for another writer's lock (then BusyError).
    durable: synchronous=FULL (a committed stage survives power loss).
    """
    return _core._open(_os.fspath(path), read_only=read_only, create=create,
                       busy_timeout_ms=busy_timeout_ms, durable=durable)


# ---- SQL ---------------------------------------------------------------------------


def _sql(self, sql, params=None, *, as_dict=False, write=False, max_rows=None):
    """Runs one SQL statement with sgdb's functions (scene_at, edges_at, robot_at,
    diff, history, room_of, path, plan_step, ...) and returns its rows: tuples,
    or dicts keyed by column name with as_dict=True.

    params: a sequence for ? placeholders or a dict for :name ones.
    Read-only unless write=True: a statement that would write (or ATTACH,
    BEGIN, a writing PRAGMA) raises ReadOnlyError and changes nothing.
    max_rows: raise TooLargeError past this many rows (default: no limit).
    """
    columns, rows = self._sql(sql, params, write, -1 if max_rows is None else int(max_rows))
    if as_dict:
        return [dict(zip(columns, r)) for r in rows]
    return rows


def _sql_columns(self, sql, params=None, *, write=False):
    """Like sql(), returning (column names, rows of tuples)."""
    columns, rows = self._sql(sql, params, write, -1)
    return list(columns), rows


def _sql_df(self, sql, params=None, *, write=False, max_rows=None):
    """sql() as a pandas DataFrame (needs pandas: python3-pandas)."""
    try:
        import pandas as pd
    except ImportError as e:  # pragma: no cover - depends on the machine
        raise ImportError("Store.sql_df needs pandas (Debian: python3-pandas)") from e
    columns, rows = self._sql(sql, params, write, -1 if max_rows is None else int(max_rows))
    return pd.DataFrame.from_records(rows, columns=list(columns))


Store.sql = _sql
Store.sql_columns = _sql_columns
Store.sql_df = _sql_df

# ---- worlds as Python data -----------------------------------------------------------


def _scene_to_dict(self):
    """The GRID scene-graph file as a dict ({"nodes": [...], "edges": [...], ...})."""
    return _json.loads(self.to_json())


def _robot_to_dict(self):
    """The GRID robot-graph file as a dict."""
    return _json.loads(self.to_json())


def _scene_from_dict(d, where="<dict>"):
    """A SceneGraph from a dict in the GRID layout (validated as a file would be)."""
    return SceneGraph.from_json(_json.dumps(d), where)


def _robot_from_dict(d, where="<dict>"):
    """A RobotGraph from a dict in the GRID layout."""
    return RobotGraph.from_json(_json.dumps(d), where)


def _world_to_dict(self):
    """{"scene_graph": <GRID scene-graph dict>, "robot_graph": <GRID robot-graph dict>}."""
    return {"scene_graph": _json.loads(self.scene.to_json()),
            "robot_graph": _json.loads(self.robot.to_json())}


def _world_to_json(self, indent=None):
    """to_dict() as JSON text (each part byte-identical to a GRID file: see
    World.scene.to_json() and World.robot.to_json())."""
    return _json.dumps(self.to_dict(), indent=indent)


def _world_from_dict(d, where="<dict>"):
    """A World from {"scene_graph": ..., "robot_graph": ...} (GRID layout dicts)."""
    return World(_robot_from_dict(d["robot_graph"], where + ".robot_graph"),
                 _scene_from_dict(d["scene_graph"], where + ".scene_graph"))


def _world_from_json(text, where="<json>"):
    """A World from World.to_json() text."""
    return _world_from_dict(_json.loads(text), where)


def _node_attrs(n):
    return {"type": n.type, "label": n.label, "color": n.color, "state": n.state,
            "operations": list(n.operations), "position": list(n.position), "uid": n.uid}


def _world_to_networkx(self, robot=True):
    """The world as a networkx.DiGraph (needs networkx: python3-networkx).

    Scene nodes are keyed by their id with their attributes (type, label, color,
    state, operations, position, uid); edges go container -> content with
    their type.  With robot=True the four robot slots are added as nodes
    ("robot", "near", "held", "room", attribute slot=True) with a "slot" edge
    to the scene node each is a copy of (matched by uid; in a world without
    uids, one read from a file, by type and label when that is unique).
    """
    try:
        import networkx as nx
    except ImportError as e:  # pragma: no cover - depends on the machine
        raise ImportError("World.to_networkx needs networkx (Debian: python3-networkx)") from e
    g = nx.DiGraph()
    for n in self.scene.nodes:
        g.add_node(n.id, **_node_attrs(n))
    for e in self.scene.edges:
        # GRID writes a placed object's `in` edge from the object to its
        # container; every `in` edge here goes container -> content.
        a, b = e.source, e.target
        if e.type == "in" and self.scene.container_of(a) == b:
            a, b = b, a
        g.add_edge(a, b, type=e.type, id=e.id)
    if robot:
        by_uid = {n.uid: n.id for n in self.scene.nodes if n.uid}
        by_name = {}
        for n in self.scene.nodes:
            by_name.setdefault((n.type, n.label), []).append(n.id)
        for name, slot in (("robot", self.robot.robot), ("near", self.robot.near),
                           ("held", self.robot.held), ("room", self.robot.room)):
            g.add_node(name, **_node_attrs(slot), slot=True)
            if name == "robot" or slot.blank:
                continue
            if slot.uid:
                target = by_uid.get(slot.uid)
            else:
                same = by_name.get((slot.type, slot.label), [])
                target = same[0] if len(same) == 1 else None
            if target is not None:
                g.add_edge(name, target, type="slot")
    return g


SceneGraph.to_dict = _scene_to_dict
SceneGraph.from_dict = staticmethod(_scene_from_dict)
RobotGraph.to_dict = _robot_to_dict
RobotGraph.from_dict = staticmethod(_robot_from_dict)
World.to_dict = _world_to_dict
World.to_json = _world_to_json
World.from_dict = staticmethod(_world_from_dict)
World.from_json = staticmethod(_world_from_json)
World.to_networkx = _world_to_networkx


# ---- the planner (LibTorch), loaded on first use ------------------------------------

def __getattr__(name):
    if name in ("Planner", "Prediction", "LoopResult", "LoopStep", "StepResult"):
        from . import _planner_api
        value = getattr(_planner_api, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'sgdb' has no attribute {name!r}")


from . import datasets  # noqa: E402  (torch-free; needs the classes above)


def planner_available() -> bool:
    """Whether this build has the planner (sgdb._planner, LibTorch)."""
    import importlib.util
    return importlib.util.find_spec("sgdb._planner") is not None
