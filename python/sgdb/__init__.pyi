# Type stub of the `sgdb` package: the classes of the C++ core (sgdb._core,
# python/core_*.cc), the Python additions of python/sgdb/__init__.py (open,
# Store.sql*, World/SceneGraph/RobotGraph to_dict & co.) and sgdb.Planner
# (python/sgdb/_planner_api.py with the classes of sgdb._planner).
#
# Argument names and defaults are those of the bindings (py::arg); a
# parameter the bindings leave unnamed (arg0) is positional-only here.
# tests/python/test_stubs.py checks this file against the imported package.
import builtins
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, ClassVar, Final, Literal, TypedDict, overload

import numpy as np
from numpy.typing import NDArray
from typing_extensions import Self, Unpack

from . import datasets as datasets

__version__: str
__all__ = [
    "open", "Store", "Episode", "EpisodeInfo", "World", "Goal", "GoalTest", "goal_between", "SceneGraph", "RobotGraph", "Node", "Edge",
    "Subtask", "Task", "ChangeSet", "StageInfo", "SceneInfo", "TaskInfo", "ApplyResult",
    "ImportReport", "ExportReport", "diff", "apply", "violations", "start_world",
    "parse_tasks", "dsg_load", "dsg_dump", "ACTIONS", "Planner", "Prediction", "LoopResult", "LoopStep", "StepResult", "datasets", "Error", "InvalidArgumentError",
    "NotFoundError", "BadInputError", "PreconditionError", "SchemaError", "StorageError",
    "ReadOnlyError", "FullError", "BusyError", "ModelError", "TooLargeError", "TimeoutError",
    "InternalError",
]

# ---- argument types ------------------------------------------------------------------

_StrPath = str | os.PathLike[str]
# A scene is named by its name (str) or its id (int).
_SceneRef = str | int
# A subtask as a Subtask or as its text "ACTION LABEL ID" ("pick teacup 3").
_SubtaskLike = Subtask | str
# A blueprint: a SceneGraph, a GRID scene-graph file path, or the file's JSON text.
_Blueprint = SceneGraph | str | os.PathLike[str]
# An SQL parameter (bool counts as int; bytes-like values are blobs).
_SqlParam = int | float | str | bytes | bytearray | memoryview | None
_SqlParams = Sequence[_SqlParam] | Mapping[str, _SqlParam] | None
# A DSG label space: {label: name}, a list of names (label = index), or a JSON
# label-space file; None: the file's own metadata (docs/dsg.md).
_LabelSpace = Mapping[int, str] | Sequence[str] | str | os.PathLike[str] | None
# A Spark-DSG file path, or its JSON text (a str starting with '{').
_DsgSource = str | os.PathLike[str]

# ---- errors ----------------------------------------------------------------------------

class Error(Exception):
    """Every error sgdb raises.  `code` names the kind (the C++ engine::Code)."""

    code: ClassVar[str]

class InvalidArgumentError(Error, ValueError):
    """A bad argument (unknown episode, bad option value)."""

class NotFoundError(Error, LookupError):
    """A named thing does not exist (file, scene, episode, stage, node)."""

class BadInputError(Error, ValueError):
    """Malformed or inconsistent input data (JSON, dataset files)."""

class PreconditionError(Error):
    """A subtask's precondition fails in the current stage; nothing was written."""

class SchemaError(Error):
    """The database schema is unknown or newer."""

class StorageError(Error):
    """SQLite reported an error."""

class ReadOnlyError(Error):
    """The database or the statement may not write."""

class FullError(Error):
    """Disk or database full."""

class BusyError(Error):
    """Another writer held the database past the busy timeout."""

class ModelError(Error):
    """A planner, model or checkpoint problem."""

class TooLargeError(Error):
    """Over a stated limit."""

class TimeoutError(Error, builtins.TimeoutError):
    """Ran past its time budget."""

class InternalError(Error):
    """A bug in sgdb."""

# ---- the vocabulary: nodes, edges, graphs, worlds, subtasks ----------------------------

ACTIONS: Final[list[str]]
"""The eight actions, in the order of Prediction.action_log_probs:
move pick place_to RevOpen RevClose LongOpen LongClose finish."""

class Node:
    """A scene-graph node (or a robot slot).  type: 'floor', 'room',
    'large_object', 'small_object', 'robot', or '' for blank."""

    id: int
    type: str
    color: str
    label: str
    state: str
    operations: list[str]
    position: list[float]
    uid: int
    """The object's identity across stages (GRID re-numbers a placed object)."""
    def __init__(
        self,
        id: int,
        type: str = "",
        label: str = "",
        color: str = "",
        state: str = "",
        operations: Sequence[str] = [],
        position: Sequence[float] = [],
    ) -> None: ...
    @property
    def blank(self) -> bool:
        """True for GRID's left-behind node of a picked object."""
    def has_operation(self, op: str) -> bool: ...
    def same_as(self, other: Node) -> bool:
        """Equality as GRID's comparison counts it (uid ignored)."""
    def __eq__(self, other: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]

class Edge:
    """An edge: id, type ('in' in scene graphs), source, target, label."""

    id: int
    type: str
    source: int
    target: int
    label: str
    def __init__(self, id: int, source: int, target: int, type: str = "in", label: str = "") -> None: ...

class SceneGraph:
    """A scene graph: nodes and edges in file order (a tree of `in` edges
    floor -> rooms -> large -> small objects)."""

    version: str
    def __init__(self) -> None: ...
    @staticmethod
    def from_json(text: str, where: str = "<json>") -> SceneGraph:
        """Parses a GRID scene-graph file's text; raises BadInputError naming `where`."""
    @staticmethod
    def read(path: str) -> SceneGraph:
        """Reads a GRID scene-graph file."""
    def to_json(self) -> str:
        """The GRID file text (the authors' layout, byte for byte)."""
    @property
    def nodes(self) -> list[Node]:
        """The nodes, in file order (copies)."""
    @property
    def edges(self) -> list[Edge]:
        """The edges, in file order (copies)."""
    def has_node(self, id: int) -> bool: ...
    def find_node(self, id: int) -> Node | None: ...
    def node(self, id: int) -> Node:
        """The node with this id; raises NotFoundError."""
    def add_node(self, node: Node) -> None: ...
    def add_edge(self, edge: Edge) -> None: ...
    def replace_node(self, node: Node) -> None: ...
    def container_of(self, id: int) -> int | None: ...
    def room_of(self, id: int) -> int | None: ...
    def contents_of(self, id: int) -> list[int]: ...
    def same_as(self, other: SceneGraph) -> bool: ...
    def __len__(self) -> int: ...
    def __contains__(self, id: int, /) -> bool: ...
    # python/sgdb/__init__.py
    def to_dict(self) -> dict[str, Any]:
        """The GRID scene-graph file as a dict ({"nodes": [...], "edges": [...], ...})."""
    @staticmethod
    def from_dict(d: Mapping[str, Any], where: str = "<dict>") -> SceneGraph: ...

class RobotGraph:
    """The robot graph: four slots (robot, near, held, room), each a Node
    (blank when empty).  Reading a slot gives a copy: assign a whole Node to
    change it."""

    robot: Node
    near: Node
    held: Node
    room: Node
    def __init__(self) -> None: ...
    @staticmethod
    def from_json(text: str, where: str = "<json>") -> RobotGraph: ...
    @staticmethod
    def read(path: str) -> RobotGraph: ...
    def to_json(self) -> str:
        """The GRID robot-graph file text."""
    @property
    def holding(self) -> bool: ...
    @property
    def slots(self) -> list[Node]:
        """[robot, near, held, room]."""
    def same_as(self, other: RobotGraph) -> bool: ...
    # python/sgdb/__init__.py
    def to_dict(self) -> dict[str, Any]: ...
    @staticmethod
    def from_dict(d: Mapping[str, Any], where: str = "<dict>") -> RobotGraph: ...

class World:
    """The robot graph and the scene graph of one stage."""

    robot: RobotGraph
    scene: SceneGraph
    def __init__(self, robot: RobotGraph = ..., scene: SceneGraph = ...) -> None: ...
    def copy(self) -> World: ...
    # python/sgdb/__init__.py
    def to_dict(self) -> dict[str, Any]:
        """{"scene_graph": <GRID scene-graph dict>, "robot_graph": <GRID robot-graph dict>}."""
    def to_json(self, indent: int | str | None = None) -> str: ...
    @staticmethod
    def from_dict(d: Mapping[str, Any], where: str = "<dict>") -> World: ...
    @staticmethod
    def from_json(text: str, where: str = "<json>") -> World: ...
    def to_networkx(self, robot: bool = True) -> Any:
        """A networkx.DiGraph (needs networkx; typed Any so that the stub does
        not need networkx's)."""

class Subtask:
    """One step <action, object>, written 'ACTION LABEL ID'."""

    action: str
    """One of ACTIONS (setting another name raises InvalidArgumentError)."""
    label: str
    object: int
    def __init__(self, action: str, label: str, object: int) -> None: ...
    @staticmethod
    def parse(text: str) -> Subtask:
        """Parses 'ACTION LABEL ID'; raises BadInputError naming the text."""
    def __eq__(self, other: builtins.object, /) -> bool: ...
    def __hash__(self) -> int: ...

class Task:
    """A dataset task: id, type, instruction, ground-truth subtasks."""

    @property
    def id(self) -> int: ...
    @property
    def type(self) -> str: ...
    @property
    def instruction(self) -> str: ...
    @property
    def subtasks(self) -> list[Subtask]: ...

class ChangeSet:
    """What changed between two worlds: nodes as (before, after) pairs (None
    before = added, None after = removed), edges added and removed, robot
    slots changed.  False when nothing changed."""

    @property
    def nodes(self) -> list[tuple[Node | None, Node | None]]: ...
    @property
    def edges_added(self) -> list[Edge]: ...
    @property
    def edges_removed(self) -> list[Edge]: ...
    @property
    def robot_slots(self) -> list[tuple[Node | None, Node | None]]: ...
    def empty(self) -> bool: ...
    def __bool__(self) -> bool: ...

class Goal:
    """What a task must reach, as facts over the node ids of a reference world
    (engine/goal.h): in(object, target), holds(object), hand_empty,
    state(object, 'open'|'closed'), near(object), room(room); with
    others_unchanged, every other object stays where it was."""

    others_unchanged: bool
    @staticmethod
    def from_json(text: str, world: World | None = None) -> Goal:
        """Parses goal JSON; with `world`, nodes must exist there and labels match."""
    def to_json(self, world: World | None = None) -> str: ...
    def describe(self, world: World) -> str:
        """One line for people: 'in(pear 45, desk 37); state(dresser 36, closed)'."""
    @property
    def empty(self) -> bool: ...
    def __len__(self) -> int: ...

class GoalTest:
    """A goal resolved against its reference world, cheap to check on many worlds."""

    def __init__(self, goal: Goal, reference: World) -> None: ...
    def satisfied(self, world: World) -> bool: ...
    def unmet_count(self, world: World) -> int: ...
    def unmet(self, world: World) -> list[str]:
        """Each unmet part, for people."""

def goal_between(reference: World, final: World, with_near: bool = False) -> Goal:
    """The goal a final world reaches from `reference` (objects matched by uid)."""

def diff(a: World, b: World) -> ChangeSet:
    """The change from world `a` to world `b` (by node id, edge id and slot)."""

def violations(world: World, subtask: _SubtaskLike, profile: str = "grid") -> list[str]:
    """Every violated precondition of `subtask` in `world` (empty: executable)."""

def apply(world: World, subtask: _SubtaskLike, check: bool = True, profile: str = "grid") -> ChangeSet:
    """Applies `subtask` to `world` in place; raises PreconditionError, leaving
    `world` unchanged, when a precondition fails."""

def start_world(blueprint: SceneGraph, near: int | None = None, holding: int | None = None) -> World:
    """A stage 0 for a blueprint: the robot near node `near` (and in its room),
    optionally holding node `holding`."""

def parse_tasks(text: str, where: str = "<json>") -> list[Task]:
    """Parses a GRID scene.N.instr.json file's text into Tasks."""

# ---- Spark-DSG / Hydra scene graphs (docs/dsg.md) ----------------------------------------

class _DsgReport(TypedDict):
    """What dsg_load / Store.import_dsg mapped and dropped."""

    format: str
    rooms: int
    large: int
    small: int
    dropped: dict[str, int]
    edges_read: int
    unknown_labels: dict[int, int]
    nearest_room: int
    made_room: bool
    mesh: bool
    notes: list[str]
    summary: str

def dsg_load(
    source: _DsgSource,
    *,
    labels: _LabelSpace = None,
    room_labels: _LabelSpace = None,
    large_labels: Sequence[str] | None = None,
    large_min_volume: float = 0.0,
    keep_color: bool = False,
) -> tuple[SceneGraph, _DsgReport, dict[int, int]]:
    """A Spark-DSG / Hydra JSON scene graph as (scene_graph, report, ids): ids
    maps DSG node ids to sgdb node ids."""

def dsg_dump(
    scene_graph: SceneGraph,
    *,
    labels: _LabelSpace = None,
    room_labels: _LabelSpace = None,
    sgdb_metadata: bool = True,
) -> str:
    """A scene graph as Spark-DSG 1.1.3 JSON text (dsg_load(dsg_dump(g)) gives g back)."""

# ---- the store -----------------------------------------------------------------------

class SceneInfo:
    @property
    def id(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def grid_number(self) -> int | None: ...
    @property
    def nodes(self) -> int: ...
    @property
    def tasks(self) -> int: ...
    @property
    def episodes(self) -> int: ...

class TaskInfo:
    @property
    def id(self) -> int: ...
    @property
    def scene(self) -> int: ...
    @property
    def task(self) -> Task:
        """The dataset task (task.id is the dataset's K)."""

class EpisodeInfo:
    @property
    def id(self) -> int: ...
    @property
    def scene(self) -> int: ...
    @property
    def task(self) -> int | None: ...
    @property
    def instruction(self) -> str: ...
    @property
    def origin(self) -> str:
        """'import', 'plan', 'api' or 'generate'."""
    @property
    def profile(self) -> str: ...
    @property
    def finished(self) -> bool: ...
    @property
    def latest(self) -> int: ...

class StageInfo:
    """A stage of an episode: its index, its cause ('initial', 'subtask',
    'observation') and the subtask executed at it."""

    @property
    def stage(self) -> int: ...
    @property
    def cause(self) -> str: ...
    @property
    def subtask(self) -> Subtask | None: ...

class ApplyResult:
    """What Episode.apply wrote: the stage, the ChangeSet, whether the
    episode is now finished."""

    @property
    def stage(self) -> int: ...
    @property
    def changes(self) -> ChangeSet: ...
    @property
    def finished(self) -> bool: ...

class ImportReport:
    @property
    def scenes(self) -> int: ...
    @property
    def tasks(self) -> int: ...
    @property
    def stages(self) -> int: ...
    @property
    def anomalies(self) -> int:
        """Ground-truth subtasks naming a node blank at their stage (imported as written)."""
    @property
    def files(self) -> int: ...
    @property
    def json_bytes(self) -> int: ...

class ExportReport:
    @property
    def files(self) -> int: ...
    @property
    def bytes(self) -> int: ...

class Episode:
    """One episode (a task being carried out) of a Store: its stages are
    versions of the world.  Holds its Store open."""

    @property
    def id(self) -> int: ...
    @property
    def store(self) -> Store: ...
    def set_goal(self, goal: Goal | str | dict[str, Any], stage: int | None = None,
                 source: str = "caller") -> None:
        """Stores the episode's goal over the node ids of `stage` (default: the newest)."""
    def goal(self) -> tuple[Goal, int, str] | None:
        """(Goal, reference stage, source), or None without a goal."""
    def clear_goal(self) -> None: ...
    def info(self) -> EpisodeInfo:
        """Everything about the episode in one read."""
    @property
    def scene(self) -> int: ...
    @property
    def task(self) -> int | None: ...
    @property
    def instruction(self) -> str: ...
    @property
    def origin(self) -> str: ...
    @property
    def profile(self) -> str: ...
    @property
    def finished(self) -> bool: ...
    @property
    def latest(self) -> int:
        """The index of the newest stage."""
    def stages(self, first: int | None = None, last: int | None = None) -> list[StageInfo]:
        """StageInfo of stages first..last (inclusive; default all)."""
    def stage(self, stage: int) -> World:
        """The World of a stage, exactly as it was; raises NotFoundError."""
    def current(self) -> World:
        """The World of the newest stage."""
    def apply(self, subtask: _SubtaskLike, check: bool = True) -> ApplyResult:
        """Checks the subtask against the newest stage and writes the next
        stage; raises PreconditionError (nothing written)."""
    def observe(self, world: World) -> int:
        """Writes an observed world as a new stage; returns its index."""
    def diff(self, a: int, b: int | None = None) -> ChangeSet:
        """The ChangeSet from stage a to stage b (default: the newest)."""
    def __eq__(self, other: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]

class Store:
    """A versioned scene-graph database (SQLite).  Open with sgdb.open().
    Every write is one transaction: a failed call writes nothing."""

    @property
    def path(self) -> str: ...
    @property
    def read_only(self) -> bool: ...
    @property
    def closed(self) -> bool: ...
    @property
    def schema_version(self) -> int: ...
    def close(self) -> None:
        """Closes the database (later calls raise InvalidArgumentError)."""
    def __enter__(self) -> Self: ...
    def __exit__(self, *args: object) -> None: ...
    def scenes(self) -> list[SceneInfo]: ...
    def scene(self, scene: _SceneRef) -> SceneInfo: ...
    def add_scene(self, name: str, blueprint: _Blueprint, grid_number: int | None = None) -> SceneInfo: ...
    def blueprint(self, scene: _SceneRef) -> SceneGraph: ...
    def tasks(self, scene: _SceneRef) -> list[TaskInfo]: ...
    def new_episode(
        self,
        scene: _SceneRef,
        instruction: str = "",
        *,
        near: int | None = None,
        holding: int | None = None,
        world: World | None = None,
        task: int | None = None,
        origin: str = "api",
        profile: str = "grid",
    ) -> Episode: ...
    def episode(self, id: int) -> Episode: ...
    def episodes(self, scene: _SceneRef | None = None) -> list[Episode]: ...
    def import_grid(self, dir: _StrPath, threads: int = 0) -> ImportReport:
        """Imports a GRID-layout directory in one transaction (all or nothing)."""
    def export_grid(
        self,
        out: _StrPath,
        scene: _SceneRef | None = None,
        episode: int | None = None,
        stage: int | None = None,
    ) -> ExportReport: ...
    def import_dsg(
        self,
        source: _DsgSource,
        name: str,
        *,
        labels: _LabelSpace = None,
        room_labels: _LabelSpace = None,
        large_labels: Sequence[str] | None = None,
        large_min_volume: float = 0.0,
        keep_color: bool = False,
    ) -> tuple[SceneInfo, _DsgReport, dict[int, int]]:
        """dsg_load, then stores the scene graph as scene `name` (one transaction)."""
    def export_dsg(
        self,
        out: _StrPath | None = None,
        *,
        scene: _SceneRef | None = None,
        episode: int | None = None,
        stage: int | None = None,
        labels: _LabelSpace = None,
        room_labels: _LabelSpace = None,
    ) -> str:
        """A scene's blueprint or an episode's stage (default: the newest) as
        Spark-DSG JSON, written to `out` when given; returns the text.  Give
        scene= or episode= (one of them)."""
    # python/sgdb/__init__.py: SQL with sgdb's functions (scene_at, edges_at,
    # robot_at, diff, history, room_of, path, plan_step, ...).
    @overload
    def sql(
        self,
        sql: str,
        params: _SqlParams = None,
        *,
        as_dict: Literal[False] = False,
        write: bool = False,
        max_rows: int | None = None,
    ) -> list[tuple[Any, ...]]: ...
    @overload
    def sql(
        self,
        sql: str,
        params: _SqlParams = None,
        *,
        as_dict: Literal[True],
        write: bool = False,
        max_rows: int | None = None,
    ) -> list[dict[str, Any]]: ...
    def sql_columns(
        self, sql: str, params: _SqlParams = None, *, write: bool = False
    ) -> tuple[list[str], list[tuple[Any, ...]]]: ...
    def sql_df(
        self, sql: str, params: _SqlParams = None, *, write: bool = False, max_rows: int | None = None
    ) -> Any:
        """A pandas.DataFrame (needs pandas; typed Any so that the stub does not
        need pandas')."""

def open(
    path: _StrPath,
    *,
    read_only: bool = False,
    create: bool = True,
    busy_timeout_ms: int = 5000,
    durable: bool = False,
) -> Store:
    """Opens (creating and migrating it if needed) an sgdb database; ":memory:" works."""

def planner_available() -> bool:
    """Whether this build has the planner (sgdb._planner, LibTorch)."""

# ---- the planner (sgdb._planner_api, loaded on first use of sgdb.Planner) -------------
#
# Prediction, LoopStep, LoopResult and StepResult are the result types of
# Planner's methods; at run time they live in sgdb._planner (also
# sgdb._planner_api), not as attributes of sgdb.

class _LoopOptions(TypedDict, total=False):
    max_steps: int
    mask_infeasible: bool
    top_objects: int
    detect_loops: bool
    avoid_undo: bool
    place_in_room: bool
    avoid_noop: bool
    avoid_revisit: bool
    split_long: bool
    doubtful_below: float

class _PlanOptions(_LoopOptions, total=False):
    # the search's (the default; the loop rules above need greedy=True)
    beam: int
    expand: int
    max_depth: int
    max_expansions: int
    dedup: bool
    unmet_cost: float
    coverage_cost: float
    goal_reader: str | os.PathLike[str]

class Prediction:
    """One planning step: the decoded subtask and the network's distributions
    (NumPy arrays of log-probabilities)."""

    @property
    def subtask(self) -> Subtask:
        """argmax action with argmax object (floor 0 for finish)."""
    @property
    def action_log_probs(self) -> NDArray[np.float32]:
        """float32[8], indexed like sgdb.ACTIONS."""
    @property
    def object_ids(self) -> NDArray[np.int64]:
        """int64[N]: the scene node ids the network scored."""
    @property
    def object_log_probs(self) -> NDArray[np.float32]:
        """float32[N], aligned with object_ids."""
    def probability(self, subtask: Subtask) -> float:
        """The probability the network gives a subtask (action x object)."""
    def best_feasible(self, world: World, profile: str = "grid", top_objects: int = 16) -> Subtask | None:
        """The most probable executable subtask in `world`."""

class LoopStep:
    @property
    def stage(self) -> int:
        """The stage the subtask was executed at."""
    @property
    def subtask(self) -> Subtask: ...
    @property
    def network_choice(self) -> Subtask: ...
    @property
    def masked(self) -> bool: ...
    @property
    def undo_avoided(self) -> bool: ...
    @property
    def moved_first(self) -> bool: ...
    @property
    def noop_avoided(self) -> bool: ...
    @property
    def revisit_avoided(self) -> bool: ...
    @property
    def part(self) -> int: ...
    @property
    def confidence(self) -> float:
        """The network's probability of the executed subtask."""
    @property
    def top_confidence(self) -> float:
        """The network's probability of its own first choice."""
    @property
    def predict_ms(self) -> float: ...
    @property
    def step_ms(self) -> float: ...

class LoopResult:
    """The closed loop's result: the executed steps, whether the network said
    finish, why the loop stopped."""

    @property
    def steps(self) -> list[LoopStep]: ...
    @property
    def subtasks(self) -> list[Subtask]: ...
    @property
    def finished(self) -> bool: ...
    @property
    def stop(self) -> str:
        """Why the loop stopped (the stop reason's name)."""
    @property
    def detail(self) -> str: ...
    @property
    def final_stage(self) -> int: ...
    @property
    def masked(self) -> int:
        """Steps where masking changed the network's choice."""
    @property
    def untouched(self) -> list[str]:
        """Objects the instruction names that no step touched."""
    @property
    def doubtful(self) -> list[int]:
        """Indices of the steps whose network's first choice had a low probability."""
    @property
    def searches(self) -> int:
        """Searches run (1 + re-plans); 0 for the greedy loop."""
    @property
    def expansions(self) -> int:
        """States the searches expanded."""
    @property
    def goal_met(self) -> bool | None:
        """Whether the episode's goal holds at the end (None: no goal)."""
    @property
    def goal_unmet(self) -> list[str]:
        """The goal's parts that do not hold at the end."""
    @property
    def undo_avoided(self) -> int: ...
    @property
    def moved_first(self) -> int: ...
    @property
    def noop_avoided(self) -> int: ...
    @property
    def revisit_avoided(self) -> int: ...
    @property
    def parts(self) -> list[str]: ...
    @property
    def total_ms(self) -> float: ...
    def to_json(self) -> str:
        """The same JSON as `sgdb plan --json`."""

class StepResult:
    """The next subtask for a robot that executes steps itself."""

    @property
    def subtask(self) -> Subtask | None:
        """The subtask to execute (None: nothing executable)."""
    @property
    def network_choice(self) -> Subtask: ...
    @property
    def confidence(self) -> float:
        """The network's probability of `subtask` (action x object)."""
    @property
    def masked(self) -> bool: ...
    @property
    def stage(self) -> int:
        """The stage it was planned at."""
    @property
    def finish(self) -> bool: ...

class Planner:
    """The GRID planner: instruction + robot graph + scene graph -> next
    subtask.  Immutable after load(); may be shared by threads."""

    def __init__(self, impl: Any) -> None: ...
    @classmethod
    def load(
        cls,
        path: _StrPath | None = None,
        *,
        encoder_path: _StrPath | None = None,
        threads: int = 0,
        max_nodes: int = 1000,
    ) -> Planner:
        """Loads a checkpoint (None: the shipped default model); raises
        NotFoundError or ModelError."""
    @property
    def info(self) -> dict[str, Any]:
        """path, variant, encoder_id, config, epochs, val_subtask_acc, max_words."""
    def predict(self, world: World, instruction: str) -> Prediction: ...
    def predict_batch(self, queries: Iterable[tuple[World, str]]) -> list[Prediction]: ...
    def featurize(self, world: World, instruction: str) -> dict[str, NDArray[Any]]:
        """words [L, D], instruction [D], robot [4, T], scene [N, T], scene_adj
        [N, N] (bool), node_ids [N]."""
    @overload
    def plan(
        self,
        store_or_episode: Episode,
        episode: str | None = None,
        instruction: str | None = None,
        *,
        on_step: Callable[[LoopStep], object] | None = None,
        greedy: bool = False,
        **options: Unpack[_PlanOptions],
    ) -> LoopResult: ...
    @overload
    def plan(
        self,
        store_or_episode: Store,
        episode: int | Episode,
        instruction: str | None = None,
        *,
        on_step: Callable[[LoopStep], object] | None = None,
        greedy: bool = False,
        **options: Unpack[_PlanOptions],
    ) -> LoopResult: ...
    @overload
    def plan_step(
        self,
        store_or_episode: Episode,
        episode: str | None = None,
        instruction: str | None = None,
        *,
        apply: bool = False,
        **loop_options: Unpack[_LoopOptions],
    ) -> StepResult: ...
    @overload
    def plan_step(
        self,
        store_or_episode: Store,
        episode: int | Episode,
        instruction: str | None = None,
        *,
        apply: bool = False,
        **loop_options: Unpack[_LoopOptions],
    ) -> StepResult: ...
