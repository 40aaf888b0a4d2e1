"""Store and Episode: opening, scenes, episodes, apply, observe, errors."""

import pytest

import sgdb
from conftest import HOME


def test_open_create_and_reopen(tmp_path):
    p = tmp_path / "a.db"
    with sgdb.open(p) as s:
        assert s.path == str(p)
        assert s.schema_version >= 1
        assert not s.read_only
        s.add_scene("home", HOME)
    with sgdb.open(p, read_only=True) as s:
        assert s.read_only
        assert [i.name for i in s.scenes()] == ["home"]


def test_open_missing_without_create(tmp_path):
    with pytest.raises(sgdb.NotFoundError):
        sgdb.open(tmp_path / "missing.db", create=False)
    with pytest.raises(sgdb.NotFoundError):
        sgdb.open(tmp_path / "missing.db", read_only=True)
    assert not (tmp_path / "missing.db").exists()


def test_closed_store_refuses(tmp_path):
    s = sgdb.open(tmp_path / "c.db")
    s.close()
    assert s.closed
    with pytest.raises(sgdb.InvalidArgumentError, match="closed"):
        s.scenes()


def test_read_only_store_refuses_writes(tmp_path):
    p = tmp_path / "ro.db"
    with sgdb.open(p) as s:
        s.add_scene("home", HOME)
    with sgdb.open(p, read_only=True) as s:
        with pytest.raises(sgdb.ReadOnlyError):
            s.add_scene("again", HOME)
        with pytest.raises(sgdb.ReadOnlyError):
            s.new_episode("home", near=20)
        with pytest.raises(sgdb.ReadOnlyError):
            s.sql("DELETE FROM scene", write=True)


def test_scenes_three_ways(store):
    g = sgdb.SceneGraph.read(str(HOME))
    a = store.add_scene("from_path", HOME)
    b = store.add_scene("from_text", HOME.read_text())
    c = store.add_scene("from_graph", g)
    assert a.nodes == b.nodes == c.nodes == len(g)
    assert store.scene("from_text").id == b.id
    assert store.scene(c.id).name == "from_graph"
    assert store.blueprint("from_path").same_as(g)
    assert store.blueprint(a.id).same_as(store.blueprint("from_graph"))
    with pytest.raises(sgdb.InvalidArgumentError):
        store.add_scene("from_path", g)  # name taken
    with pytest.raises(sgdb.NotFoundError, match="no scene named 'nope'"):
        store.scene("nope")
    with pytest.raises(sgdb.NotFoundError):
        store.blueprint(999)
    with pytest.raises(sgdb.BadInputError):
        store.add_scene("bad", "{not json")
    assert [s.name for s in store.scenes()] == ["from_path", "from_text", "from_graph"]


def test_episode_apply_and_history(home):
    store, ep = home
    assert ep.latest == 0 and not ep.finished
    assert ep.instruction.startswith("Please help me take the teacup")
    assert ep.origin == "api" and ep.profile == "grid"
    assert ep.scene == store.scene("home").id
    w0 = ep.current()
    teacup = next(n for n in w0.scene.nodes if n.label == "teacup")
    r = ep.apply(f"move teacup {teacup.id}")
    assert r.stage == 1 and not r.finished
    assert r.changes.robot_slots  # the near slot changed
    r = ep.apply(sgdb.Subtask("pick", "teacup", teacup.id))
    assert r.stage == 2
    assert ep.current().robot.holding
    assert ep.current().robot.held.label == "teacup"
    st = ep.stages()
    assert [s.stage for s in st] == [0, 1, 2]
    assert [s.cause for s in st] == ["initial", "subtask", "subtask"]
    assert str(st[0].subtask) == f"move teacup {teacup.id}"
    assert st[2].subtask is None
    assert [s.stage for s in ep.stages(1, 2)] == [1, 2]
    # stage(0) is still the world as it was
    assert ep.stage(0).scene.same_as(w0.scene)
    assert ep.stage(0).robot.same_as(w0.robot)
    d = ep.diff(0)
    assert d and d.robot_slots
    assert store.episode(ep.id) == ep
    assert [e.id for e in store.episodes("home")] == [ep.id]


def test_apply_precondition_writes_nothing(home):
    store, ep = home
    before = ep.current()
    with pytest.raises(sgdb.PreconditionError) as e:
        ep.apply("pick teacup 3")  # node 3 is not the teacup / not near
    assert "cannot pick" in str(e.value)
    assert e.value.code == "precondition failed"
    assert ep.latest == 0
    assert ep.current().scene.same_as(before.scene)
    with pytest.raises(sgdb.BadInputError):
        ep.apply("fly teacup")
    with pytest.raises(sgdb.NotFoundError):
        ep.stage(5)
    with pytest.raises(sgdb.NotFoundError):
        store.episode(12345)


def test_finish_and_finished_episode(home):
    store, ep = home
    r = ep.apply("finish floor 0")
    assert r.finished and ep.finished
    with pytest.raises(sgdb.InvalidArgumentError):
        ep.apply("finish floor 0")


def test_observe(home):
    store, ep = home
    w = ep.current()
    # A person takes the teacup away: the observed world has it on another table.
    teacup = next(n for n in w.scene.nodes if n.label == "teacup")
    kitchen_table = next(n for n in w.scene.nodes if n.label == "kitchen table")
    edges = w.scene.edges
    moved = sgdb.SceneGraph()
    moved.version = w.scene.version
    for n in w.scene.nodes:
        moved.add_node(n)
    for e in edges:
        if e.target == teacup.id:
            e = sgdb.Edge(e.id, kitchen_table.id, teacup.id, e.type, e.label)
        moved.add_edge(e)
    s = ep.observe(sgdb.World(w.robot, moved))
    assert s == 1
    assert ep.stages()[1].cause == "observation"
    assert ep.current().scene.container_of(teacup.id) == kitchen_table.id
    with pytest.raises(sgdb.BadInputError, match="no nodes"):
        ep.observe(sgdb.World())  # an empty scene is refused
    assert ep.latest == 1


def test_new_episode_variants(store):
    store.add_scene("home", HOME)
    g = store.blueprint("home")
    w = sgdb.start_world(g, near=20)
    a = store.new_episode("home", world=w, origin="test")
    assert a.origin == "test"
    assert a.current().robot.near.label == g.node(20).label
    with pytest.raises(sgdb.InvalidArgumentError):
        store.new_episode("home", near=123456)
    with pytest.raises(sgdb.NotFoundError):
        store.new_episode("nope", near=20)


def test_error_classes():
    assert issubclass(sgdb.PreconditionError, sgdb.Error)
    assert issubclass(sgdb.NotFoundError, LookupError)
    assert issubclass(sgdb.BadInputError, ValueError)
    assert issubclass(sgdb.InvalidArgumentError, ValueError)
    assert issubclass(sgdb.TimeoutError, TimeoutError)
    codes = {c.code for c in (sgdb.InvalidArgumentError, sgdb.NotFoundError, sgdb.BadInputError,
                              sgdb.PreconditionError, sgdb.SchemaError, sgdb.StorageError,
                              sgdb.ReadOnlyError, sgdb.FullError, sgdb.BusyError, sgdb.ModelError,
                              sgdb.TooLargeError, sgdb.TimeoutError, sgdb.InternalError)}
    assert len(codes) == 13
    with pytest.raises(sgdb.BadInputError):
        sgdb.Subtask.parse("")


def test_not_an_sgdb_file(tmp_path):
    p = tmp_path / "other.db"
    import sqlite3
    c = sqlite3.connect(p)
    c.execute("CREATE TABLE t(x)")
    c.execute("PRAGMA user_version = 999")
    c.commit()
    c.close()
    with pytest.raises(sgdb.SchemaError):
        sgdb.open(p)


def test_episode_goal(home):
    store, ep = home
    assert ep.goal() is None
    ep.set_goal({"facts": [{"fact": "in", "object": 3, "label": "teacup", "target": 10,
                            "target_label": "kitchen table"}]})
    g, stage, source = ep.goal()
    assert stage == 0 and source == "caller" and len(g) == 1
    rows = store.sql("SELECT fact, label, target_label, met FROM goal_of(?) ORDER BY fact_index",
                     (ep.id,))
    assert rows == [("others_unchanged", None, None, 1), ("in", "teacup", "kitchen table", 0)]
    with pytest.raises(sgdb.InvalidArgumentError, match="not 'apple'"):
        ep.set_goal('{"facts": [{"fact": "holds", "object": 3, "label": "apple"}]}')
    assert ep.goal()[0].describe(ep.stage(0)) == g.describe(ep.stage(0))  # unchanged
    ep.set_goal(sgdb.Goal.from_json('{"facts": [{"fact": "near", "object": 10}]}'), source="test")
    assert ep.goal()[2] == "test"
    ep.clear_goal()
    assert ep.goal() is None
