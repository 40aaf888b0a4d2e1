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

__all__ = ["Sample", "GridDataset", "StoreDataset", "featurized", "Suite", "SuiteTask"]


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


# ---- hand-written suites (tests/data/ood, planner/suite.h) ------------------------


@dataclasses.dataclass
class SuiteTask:
    """One hand-written task: where the robot starts, what it is told, what must hold after."""

    suite: str
    id: str
    instruction: str
    near: int
    holding: Optional[int]
    tags: list
    goal: dict          # engine/goal.h JSON over the start world's node ids
    solution: list      # a reference subtask list ("ACTION LABEL ID")


class Suite:
    """A suite file of tests/data/ood (format: tests/data/ood/README.md): a scene
    (a GRID file, the shared grid-mini scene, or a Spark-DSG file) and its tasks.
    Never train on it: it is the out-of-distribution yardstick.

        suite = datasets.Suite("tests/data/ood/house_a.tasks.json")
        report = suite.evaluate(my_policy)   # my_policy(world, instruction) -> "pick mug 3"
    """

    def __init__(self, path, grid_mini=None):
        import json

        from ._core import SceneGraph, dsg_load

        self.path = os.fspath(path)
        with open(self.path, encoding="utf-8") as f:
            d = json.load(f)
        here = os.path.dirname(self.path)
        self.name = d["name"]
        self.source = d.get("source", "")
        sc = d["scene"]
        self.available = True
        if "grid" in sc:
            self.scene = SceneGraph.read(os.path.join(here, sc["grid"]))
        elif "grid_mini" in sc:
            root = grid_mini or os.environ.get("SGDB_GRID_MINI", "")
            p = os.path.join(root, sc["grid_mini"]) if root else ""
            self.available = bool(p) and os.path.isfile(p)
            self.scene = SceneGraph.read(p) if self.available else None
        elif "dsg" in sc:
            labels = os.path.join(here, sc["labels"]) if "labels" in sc else None
            self.scene, _, _ = dsg_load(os.path.join(here, sc["dsg"]), labels=labels)
        else:
            from ._core import BadInputError
            raise BadInputError(f"{self.path}: 'scene' needs one of grid, grid_mini, dsg")
        self.tasks = [SuiteTask(self.name, t["id"], t["instruction"], t["near"], t.get("holding"),
                                list(t.get("tags", [])), t["goal"], list(t.get("solution", [])))
                      for t in d["tasks"]]

    def __len__(self):
        return len(self.tasks)

    def __iter__(self):
        return iter(self.tasks)

    def evaluate(self, policy, *, max_steps=40):
        """Runs `policy(world, instruction) -> subtask` (a Subtask or its text) on
        every task in an in-memory store, step by step, until it answers finish
        (or a subtask is refused, or max_steps); a task succeeds when it finished
        and its goal holds (sgdb.GoalTest, others unchanged), as `sgdb eval
        --suite` scores the shipped planner.  Returns a dict: tasks, success,
        success_rate, by_tag, results (per task: id, success, finished, planned,
        unmet, stop)."""
        import json

        from ._core import Error, Goal, GoalTest
        from ._core import _open

        if not self.available:
            raise FileNotFoundError(f"{self.path}: the shared grid-mini scene is not here "
                                    "(set SGDB_GRID_MINI)")
        store = _open(":memory:")
        store.add_scene(self.name, self.scene)
        results, by_tag = [], {}
        for t in self.tasks:
            ep = store.new_episode(self.name, t.instruction, near=t.near, holding=t.holding)
            w0 = ep.stage(0)
            test = GoalTest(Goal.from_json(json.dumps(t.goal), w0), w0)
            planned, finished, stop = [], False, "step limit"
            for _ in range(max_steps):
                s = policy(ep.current(), t.instruction)
                try:
                    r = ep.apply(s)
                except Error as e:
                    stop = f"refused: {e}"
                    break
                planned.append(str(s))
                if r.finished:
                    finished, stop = True, "finished"
                    break
            unmet = test.unmet(ep.current())
            ok = finished and not unmet
            results.append({"id": t.id, "success": ok, "finished": finished, "stop": stop,
                            "planned": planned, "unmet": unmet})
            for tag in t.tags:
                n, k = by_tag.get(tag, (0, 0))
                by_tag[tag] = (n + 1, k + ok)
        store.close()
        n = len(results)
        k = sum(r["success"] for r in results)
        return {"suite": self.name, "tasks": n, "success": k, "success_rate": k / n if n else 0.0,
                "by_tag": {tag: {"tasks": a, "success": b} for tag, (a, b) in sorted(by_tag.items())},
                "results": results}
