"""Store.sql: parameters, rows, dicts, DataFrames, the read-only policy."""

import subprocess
import sys

import pytest

import sgdb
from conftest import HOME


def test_rows_and_params(home):
    store, ep = home
    rows = store.sql("SELECT node, label, room_label FROM scene_at(?, ?) ORDER BY node",
                     (ep.id, 0))
    w = ep.stage(0)
    assert len(rows) == len(w.scene)
    assert rows[0][0] == 0
    assert [r[1] for r in rows] == [n.label for n in sorted(w.scene.nodes, key=lambda n: n.id)]
    named = store.sql("SELECT count(*) FROM scene_at(:e, :s)", {"e": ep.id, "s": 0})
    assert named == [(len(w.scene),)]
    dicts = store.sql("SELECT node AS node_id, label FROM scene_at(?) WHERE node = 20", [ep.id],
                      as_dict=True)
    assert dicts == [{"node_id": 20, "label": w.scene.node(20).label}]
    cols, rows = store.sql_columns("SELECT 1 AS a, 2.5 AS b, 'x' AS c, NULL AS d, x'00ff' AS e")
    assert cols == ["a", "b", "c", "d", "e"]
    assert rows == [(1, 2.5, "x", None, b"\x00\xff")]
    assert store.sql("SELECT ?, ?, ?", (True, b"ab", None)) == [(1, b"ab", None)]


def test_functions_are_registered(home):
    store, ep = home
    assert store.sql("SELECT latest_stage(?)", (ep.id,)) == [(0,)]
    room = store.sql("SELECT room_of(?, 0, 20)", (ep.id,))[0][0]
    assert room == ep.stage(0).scene.node(ep.stage(0).scene.room_of(20)).label
    assert store.sql("SELECT count(*) FROM robot_at(?)", (ep.id,)) == [(4,)]


def test_read_only_unless_asked(home):
    store, ep = home
    for bad in ["DELETE FROM stage", "DROP TABLE scene", "ATTACH ':memory:' AS x",
                "PRAGMA writable_schema = ON", "BEGIN", "INSERT INTO scene(name) VALUES ('x')"]:
        with pytest.raises(sgdb.ReadOnlyError, match="read-only"):
            store.sql(bad)
    assert ep.latest == 0 and len(store.scenes()) == 1
    # the store itself still writes after a refused statement
    ep.apply(f"move {ep.current().scene.node(3).label} 3")
    assert ep.latest == 1
    store.sql("CREATE TABLE notes(x)", write=True)
    store.sql("INSERT INTO notes VALUES (?)", ("hello",), write=True)
    assert store.sql("SELECT x FROM notes") == [("hello",)]


def test_sql_errors(home):
    store, ep = home
    with pytest.raises(sgdb.InvalidArgumentError, match="one statement"):
        store.sql("SELECT 1; SELECT 2")
    with pytest.raises(sgdb.InvalidArgumentError, match="2 parameters"):
        store.sql("SELECT ?, ?", (1,))
    with pytest.raises(sgdb.InvalidArgumentError, match="no parameter :nope"):
        store.sql("SELECT :a", {"nope": 1})
    with pytest.raises(sgdb.InvalidArgumentError, match="type list"):
        store.sql("SELECT ?", ([1],))
    with pytest.raises(sgdb.InvalidArgumentError, match="64 bits"):
        store.sql("SELECT ?", (1 << 70,))
    with pytest.raises(sgdb.StorageError, match="no such table"):
        store.sql("SELECT * FROM nope")
    with pytest.raises(sgdb.StorageError, match="scene_at"):
        store.sql("SELECT * FROM scene_at(999)")
    with pytest.raises(sgdb.TooLargeError, match="max_rows=3"):
        store.sql("SELECT node FROM scene_at(?)", (ep.id,), max_rows=3)
    assert len(store.sql("SELECT node FROM scene_at(?) LIMIT 3", (ep.id,), max_rows=3)) == 3


def test_plan_step_without_planner_is_an_sql_error(tmp_path):
    # In a fresh interpreter: no Planner loaded, so plan_step has no planner.
    code = f"""
import sgdb
s = sgdb.open(":memory:")
s.add_scene("home", {str(HOME)!r})
ep = s.new_episode("home", near=20)
try:
    s.sql("SELECT plan_step(?, 0, NULL)", (ep.id,))
except sgdb.StorageError as e:
    print("refused:", e)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "refused:" in out.stdout and "plan_step" in out.stdout and "planner" in out.stdout


def test_sql_df(home):
    pd = pytest.importorskip("pandas")
    store, ep = home
    df = store.sql_df("SELECT node, type, label FROM scene_at(?, 0)", (ep.id,))
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == ["node", "type", "label"]
    assert len(df) == len(ep.stage(0).scene)
    assert (df["type"] == "room").sum() == sum(n.type == "room" for n in ep.stage(0).scene.nodes)
