# Type stub of sgdb.datasets (python/sgdb/datasets.py): training samples for
# users who train their own models.  Checked by tests/python/test_stubs.py.
import os
from dataclasses import dataclass
from collections.abc import Container, Iterable, Iterator
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import Planner, RobotGraph, SceneGraph, Store, Subtask, Task, World

__all__ = ["Sample", "GridDataset", "StoreDataset", "featurized"]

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
