"""sgdb.datasets: samples of a GRID directory and of a database."""

import json

import pytest

import sgdb
from sgdb import datasets
from conftest import SOURCE


def test_grid_dataset(grid_mini):
    ds = datasets.GridDataset(grid_mini)
    assert ds.scenes == [2]
    tasks = json.loads((grid_mini / "scene.2.instr.json").read_text())["commands"]
    assert len(ds) == sum(len(t["low"]) for t in tasks)
    it = iter(ds)
    first = next(it)
    t0 = tasks[0]
    assert first.instruction == t0["high"]
    assert first.stage == 0 and first.task_length == len(t0["low"])
    assert str(first.target) == t0["low"][0]
    assert first.world.scene.to_json() == (
        grid_mini / "scene.2.graphs" / f"scene.2.instr.{first.task}.sg.0.json").read_text()
    second = next(it)
    assert second.stage == 1 and str(second.target) == t0["low"][1]
    with pytest.raises(sgdb.NotFoundError):
        datasets.GridDataset(grid_mini / "nope")


def test_store_dataset_matches_the_directory(mini_db, grid_mini):
    with sgdb.open(mini_db, read_only=True) as s:
        ds = datasets.StoreDataset(s)
        a = list(ds)
        b = list(datasets.GridDataset(grid_mini))
        assert len(a) == len(b) == len(ds)
        for x, y in zip(a[:200], b[:200]):
            assert (x.task, x.stage, str(x.target), x.instruction) == (y.task, y.stage, str(y.target), y.instruction)
            assert x.world.scene.same_as(y.world.scene)


def test_featurized(planner, grid_mini):
    np = pytest.importorskip("numpy")
    samples = [s for _, s in zip(range(30), datasets.GridDataset(grid_mini))]
    got = list(datasets.featurized(samples, planner))
    assert 0 < len(got) <= len(samples)
    for x, action, row in got:
        assert x["scene"].dtype == np.float32 and x["scene"].ndim == 2
        assert x["scene"].shape[0] == x["node_ids"].shape[0] == x["scene_adj"].shape[0]
        assert 0 <= action < len(sgdb.ACTIONS)
        assert row == -1 or 0 <= row < x["scene"].shape[0]


OOD = SOURCE / "tests" / "data" / "ood"


def test_suite_reference_solutions_reach_their_goals():
    """Suite.evaluate with a policy that replays each task's reference solution:
    every task succeeds (the same check as `sgdb eval --suite --replay`)."""
    suite = datasets.Suite(OOD / "house_a.tasks.json")
    assert suite.name == "house_a" and len(suite) >= 25
    steps = {}

    def replay(world, instruction):
        task = next(t for t in suite if t.instruction == instruction)
        i = steps.get(task.id, 0)
        steps[task.id] = i + 1
        return task.solution[i]

    rep = suite.evaluate(replay)
    assert rep["tasks"] == len(suite) and rep["success"] == rep["tasks"], [
        r for r in rep["results"] if not r["success"]][:2]
    assert rep["by_tag"]["label-only"]["success"] == rep["by_tag"]["label-only"]["tasks"]


def test_suite_scores_a_policy_that_does_nothing():
    suite = datasets.Suite(OOD / "apartment.tasks.json")
    rep = suite.evaluate(lambda world, instruction: "finish floor 0")
    assert rep["tasks"] == len(suite)
    assert rep["success"] == 0 and all(r["finished"] and r["unmet"] for r in rep["results"])


def test_suite_without_the_shared_scene(tmp_path):
    s = datasets.Suite(OOD / "grid_mini.tasks.json", grid_mini=str(tmp_path))
    assert not s.available
    with pytest.raises(FileNotFoundError):
        s.evaluate(lambda w, i: "finish floor 0")
