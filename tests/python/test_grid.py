"""GRID layout: import, export, and the round trip GRID -> store -> Python -> GRID."""

import filecmp
import json
import os

import pytest

import sgdb


def _files(root):
    out = []
    for d, _, fs in os.walk(root):
        out += [os.path.relpath(os.path.join(d, f), root) for f in fs if f.endswith(".json")]
    return sorted(out)


def test_import_report(mini_db, grid_mini):
    with sgdb.open(mini_db, read_only=True) as s:
        tasks = json.loads((grid_mini / "scene.2.instr.json").read_text())["commands"]
        [scene] = s.scenes()
        assert scene.name == "scene.2" and scene.grid_number == 2
        assert scene.tasks == len(tasks)
        assert len(s.episodes()) == len(tasks)
        assert len(s.tasks("scene.2")) == len(tasks)


def test_python_worlds_equal_the_files(mini_db, grid_mini):
    """Every stage read through Python serialises to its GRID file, byte for byte."""
    with sgdb.open(mini_db, read_only=True) as s:
        graphs = grid_mini / "scene.2.graphs"
        checked = 0
        for ep in s.episodes()[:40]:
            info = ep.info()
            task = next(t for t in s.tasks(info.scene) if t.id == info.task).task
            for st in ep.stages():
                w = ep.stage(st.stage)
                base = graphs / f"scene.2.instr.{task.id}"
                assert w.scene.to_json() == (base.parent / f"{base.name}.sg.{st.stage}.json").read_text()
                assert w.robot.to_json() == (base.parent / f"{base.name}.rg.{st.stage}.json").read_text()
                # and through a dict and back
                assert sgdb.World.from_dict(w.to_dict()).scene.to_json() == w.scene.to_json()
                checked += 1
        assert checked > 100


def test_export_is_byte_identical(mini_db, grid_mini, tmp_path):
    with sgdb.open(mini_db, read_only=True) as s:
        rep = s.export_grid(tmp_path / "out")
        assert rep.files > 0
    src, out = _files(grid_mini), _files(tmp_path / "out")
    assert out == src
    same, diff, errors = filecmp.cmpfiles(grid_mini, tmp_path / "out", src, shallow=False)
    assert diff == [] and errors == []


def test_export_one_episode(mini_db, tmp_path):
    with sgdb.open(mini_db, read_only=True) as s:
        ep = s.episodes()[3]
        s.export_grid(tmp_path / "one", episode=ep.id)
        files = _files(tmp_path / "one")
        assert any(f.endswith(".sg.0.json") for f in files)
        s.export_grid(tmp_path / "stage", episode=ep.id, stage=1)
        assert any(f.endswith(".sg.1.json") for f in _files(tmp_path / "stage"))
        with pytest.raises(sgdb.NotFoundError):
            s.export_grid(tmp_path / "x", scene="nope")


def test_import_is_all_or_nothing(tmp_path, grid_mini):
    # A copy of the scene with one stage file broken: nothing is imported.
    import shutil
    bad = tmp_path / "bad"
    shutil.copytree(grid_mini, bad)
    victim = sorted((bad / "scene.2.graphs").iterdir())[-1]
    victim.write_text("{ broken")
    with sgdb.open(tmp_path / "w.db") as s:
        with pytest.raises(sgdb.BadInputError, match=victim.name):
            s.import_grid(bad)
        assert s.scenes() == [] and s.episodes() == []
        with pytest.raises(sgdb.NotFoundError):
            s.import_grid(tmp_path / "nowhere")
        with pytest.raises(sgdb.InvalidArgumentError):
            s.import_grid(grid_mini, threads=100000)


def test_networkx_edges_go_container_to_content(mini_db):
    nx = pytest.importorskip("networkx")  # noqa: F841
    with sgdb.open(mini_db, read_only=True) as s:
        # an episode with a place_to: GRID writes the placed object's edge the other way
        ep = next(e for e in s.episodes()
                  if any(st.subtask is not None and st.subtask.action == "place_to" for st in e.stages()))
        w = ep.current()
        g = w.to_networkx(robot=False)
        ins = [(a, b) for a, b, d in g.edges(data=True) if d["type"] == "in"]
        assert len(ins) == len(w.scene.edges)
        assert all(w.scene.container_of(b) == a for a, b in ins)
