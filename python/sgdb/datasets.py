"""Training samples for users who train their own models.

    from sgdb import datasets
    for s in datasets.GridDataset("../shared/datasets/grid-mini"):
        s.instruction, s.world.robot, s.world.scene, s.target   # target: the ground-truth Subtask

    for s in datasets.StoreDataset(store):                     # imported episodes of a database
        ...

    planner = sgdb.Planner.load()
    for x, action, obj_row in datasets.featurized(GridDataset(d), planner):
        x["scene"]        # NumPy float32 [N, T]; action: int (sgdb.ACTIONS index); obj_row: int

A sample is one stage of a task with the subtask that the ground truth
executes at it (the GRID authors' sample unit): a task of k subtasks gives k
samples, stage 0 .. k-1.  Nothing is loaded before it is iterated; each file
is validated as `sgdb import` validates it (BadInputError naming the file).
"""

from __future__ import annotations

import dataclasses
import os
import re
from typing import Iterator, Optional

from ._core import RobotGraph, SceneGraph, Store, Subtask, World, parse_tasks

__all__ = ["Sample", "GridDataset", "StoreDataset", "featurized"]


@dataclasses.dataclass
class Sample:
    """One (task, stage) with its ground-truth next subtask."""

    dataset: str          # directory or database it came from
    scene: int            # GRID scene number (or sgdb scene id for a database)
    task: int             # task id K
    stage: int            # stage index S
    task_type: str
    instruction: str
    world: World          # robot graph + scene graph of stage S
    target: Subtask       # the subtask the ground truth executes at stage S
    task_length: int      # number of subtasks of the task

    @property
    def robot(self) -> RobotGraph:
        return self.world.robot

    @property
    def scene_graph(self) -> SceneGraph:
        return self.world.scene


_SCENE = re.compile(r"^scene\.(\d+)\.scene_graph\.json$")


class GridDataset:
    """The samples of a GRID-layout directory (scene.N.instr.json and
    scene.N.graphs/scene.N.instr.K.{sg,rg}.S.json), scene by scene, task by task."""

    def __init__(self, directory, scenes=None):
        self.directory = os.fspath(directory)
        if not os.path.isdir(self.directory):
            from ._core import NotFoundError
            raise NotFoundError(f"{self.directory}: no such directory")
        found = sorted(int(m.group(1)) for f in os.listdir(self.directory)
                       if (m := _SCENE.match(f)))
        self.scenes = [s for s in found if scenes is None or s in scenes]

    def tasks(self, scene: int):
        path = os.path.join(self.directory, f"scene.{scene}.instr.json")
        with open(path, encoding="utf-8") as f:
            return parse_tasks(f.read(), path)

    def __iter__(self) -> Iterator[Sample]:
        for n in self.scenes:
            graphs = os.path.join(self.directory, f"scene.{n}.graphs")
            for t in self.tasks(n):
                for s, target in enumerate(t.subtasks):
                    base = os.path.join(graphs, f"scene.{n}.instr.{t.id}")
                    world = World(RobotGraph.read(f"{base}.rg.{s}.json"),
                                  SceneGraph.read(f"{base}.sg.{s}.json"))
                    yield Sample(self.directory, n, t.id, s, t.type, t.instruction, world, target,
                                 len(t.subtasks))

    def __len__(self) -> int:
        return sum(len(t.subtasks) for n in self.scenes for t in self.tasks(n))


class StoreDataset:
    """The samples of a database's imported episodes (tasks with ground truth):
    stage S of each episode with the subtask recorded at S."""

    def __init__(self, store: Store, scene=None):
        self.store = store
        self.scene = scene

    def _episodes(self):
        return [e for e in self.store.episodes(self.scene) if e.task is not None]

    def __iter__(self) -> Iterator[Sample]:
        for ep in self._episodes():
            info = ep.info()
            stages = [s for s in ep.stages() if s.subtask is not None]
            task = next((t for t in self.store.tasks(info.scene) if t.id == info.task), None)
            ttype = task.task.type if task else ""
            tid = task.task.id if task else info.task
            for s in stages:
                yield Sample(self.store.path, info.scene, tid, s.stage, ttype, info.instruction,
                             ep.stage(s.stage), s.subtask, len(stages))

    def __len__(self) -> int:
        return sum(len([s for s in e.stages() if s.subtask is not None]) for e in self._episodes())


def featurized(samples, planner, *, skip_unknown=True):
    """(features, action, object_row) per sample: the planner's network input
    as NumPy arrays (Planner.featurize), the target action's index in
    sgdb.ACTIONS and the target object's row in features["scene"] (-1 for
    finish).  A sample whose target object is not among the rows is skipped
    (skip_unknown) or yields object_row -1."""
    from ._core import ACTIONS
    for s in samples:
        x = planner.featurize(s.world, s.instruction)
        action = ACTIONS.index(s.target.action)
        row = -1
        if s.target.action != "finish":
            hits = (x["node_ids"] == s.target.object).nonzero()[0]
            if len(hits):
                row = int(hits[0])
            elif skip_unknown:
                continue
        yield x, action, row
