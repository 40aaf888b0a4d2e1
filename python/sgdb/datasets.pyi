# Type stub of sgdb.datasets (python/sgdb/datasets.py): training samples for
# users who train their own models.  Checked by tests/python/test_stubs.py.
import os
from dataclasses import dataclass
from collections.abc import Container, Iterable, Iterator
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import Planner, RobotGraph, SceneGraph, Store, Subtask, Task, World

__all__ = ["Sample", "GridDataset", "StoreDataset", "featurized", "Suite", "SuiteTask"]

@dataclass
class Sample:
    """One (task, stage) with its ground-truth next subtask."""

    dataset: str
    """The directory or database it came from."""
    scene: int
    """The GRID scene number (or the sgdb scene id for a database)."""
    task: int
    """The task id K."""
    stage: int
    """The stage index S."""
    task_type: str
    instruction: str
    world: World
    """The robot graph and scene graph of stage S."""
    target: Subtask
    """The subtask the ground truth executes at stage S."""
    task_length: int
    """The number of subtasks of the task."""
    @property
    def robot(self) -> RobotGraph: ...
    @property
    def scene_graph(self) -> SceneGraph: ...

class GridDataset:
    """The samples of a GRID-layout directory, scene by scene, task by task
    (read lazily; BadInputError names a malformed file)."""

    directory: str
    scenes: list[int]
    def __init__(self, directory: str | os.PathLike[str], scenes: Container[int] | None = None) -> None: ...
    def tasks(self, scene: int) -> list[Task]: ...
    def __iter__(self) -> Iterator[Sample]: ...
    def __len__(self) -> int: ...

class StoreDataset:
    """The samples of a database's imported episodes (tasks with ground truth)."""

    store: Store
    scene: str | int | None
    def __init__(self, store: Store, scene: str | int | None = None) -> None: ...
    def __iter__(self) -> Iterator[Sample]: ...
    def __len__(self) -> int: ...

def featurized(
    samples: Iterable[Sample], planner: Planner, *, skip_unknown: bool = True
) -> Iterator[tuple[dict[str, NDArray[Any]], int, int]]:
    """(features, action, object_row) per sample: Planner.featurize's arrays,
    the target action's index in sgdb.ACTIONS and the target object's row in
    features["scene"] (-1 for finish, or for an unknown object when not
    skip_unknown)."""


@dataclass
class SuiteTask:
    """One hand-written task: where the robot starts, what it is told, what must hold after."""

    suite: str
    id: str
    instruction: str
    near: int
    holding: int | None
    tags: list[str]
    goal: dict[str, Any]
    solution: list[str]

class Suite:
    """A suite file of tests/data/ood: a scene and its hand-written tasks (never train on it)."""

    path: str
    name: str
    source: str
    available: bool
    scene: SceneGraph | None
    tasks: list[SuiteTask]
    def __init__(self, path: str | os.PathLike[str], grid_mini: str | None = None) -> None: ...
    def __len__(self) -> int: ...
    def __iter__(self) -> Iterator[SuiteTask]: ...
    def evaluate(self, policy: Any, *, max_steps: int = 40) -> dict[str, Any]:
        """Runs policy(world, instruction) -> subtask on every task; scored by the goals."""
