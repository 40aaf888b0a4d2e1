"""Worlds as Python objects: nodes, edges, slots, dicts, JSON, networkx, the updater."""

import json

import pytest

import sgdb
from conftest import HOME


@pytest.fixture
def world(home):
    """Stage 0 of an episode: its nodes carry the store's object uids, which the
    updater's nearness checks follow (a World read from a file has none)."""
    store, ep = home
    return ep.current()


def test_scene_graph_accessors(world):
    g = world.scene
    assert len(g) == len(g.nodes) > 10
    assert 0 in g and g.has_node(0)
    floor = g.node(0)
    assert floor.type == "floor"
    assert g.find_node(999999) is None
    with pytest.raises(sgdb.NotFoundError):
        g.node(999999)
    teacup = next(n for n in g.nodes if n.label == "teacup")
    table = g.container_of(teacup.id)
    assert g.node(table).type == "large_object"
    room = g.room_of(teacup.id)
    assert g.node(room).type == "room"
    assert teacup.id in g.contents_of(table)
    assert g.container_of(0) is None
    assert teacup.has_operation("pick")
    assert repr(teacup).startswith(f"Node({teacup.id}, small_object, 'teacup'")
    # every edge's ends are nodes
    ids = {n.id for n in g.nodes}
    assert all(e.source in ids and e.target in ids for e in g.edges)


def test_robot_slots(world):
    r = world.robot
    assert [s.id for s in r.slots] == [0, 1, 2, 3]
    assert r.near.label == world.scene.node(20).label
    assert r.room.type == "room"
    assert not r.holding and r.held.blank


def test_dict_and_json_round_trip(world):
    d = world.to_dict()
    assert set(d) == {"scene_graph", "robot_graph"}
    assert len(d["scene_graph"]["nodes"]) == len(world.scene)
    back = sgdb.World.from_dict(d)
    assert back.scene.same_as(world.scene) and back.robot.same_as(world.robot)
    back2 = sgdb.World.from_json(world.to_json())
    assert back2.scene.same_as(world.scene)
    # The scene graph's JSON is the GRID file's text, byte for byte.
    assert sgdb.SceneGraph.read(str(HOME)).to_json() == HOME.read_text()
    assert sgdb.start_world(sgdb.SceneGraph.read(str(HOME)), near=20).scene.same_as(world.scene)
    assert json.loads(world.scene.to_json()) == world.scene.to_dict()
    assert sgdb.SceneGraph.from_dict(world.scene.to_dict()).same_as(world.scene)
    assert sgdb.RobotGraph.from_dict(world.robot.to_dict()).same_as(world.robot)


def test_bad_json_names_the_source():
    with pytest.raises(sgdb.BadInputError, match="mine.json"):
        sgdb.SceneGraph.from_json('{"nodes": 3}', "mine.json")
    with pytest.raises(sgdb.BadInputError):
        sgdb.RobotGraph.from_json("[]")
    with pytest.raises(sgdb.NotFoundError):
        sgdb.SceneGraph.read("/nonexistent/scene.json")


def test_to_networkx(world):
    nx = pytest.importorskip("networkx")
    g = world.to_networkx()
    assert isinstance(g, nx.DiGraph)
    scene_nodes = [n for n, a in g.nodes(data=True) if not a.get("slot")]
    assert len(scene_nodes) == len(world.scene)
    teacup = next(n for n in world.scene.nodes if n.label == "teacup")
    assert g.nodes[teacup.id]["label"] == "teacup"
    assert g.has_edge(world.scene.container_of(teacup.id), teacup.id)
    # the near slot points at the scene node it is a copy of
    assert g.has_edge("near", 20)
    assert len(world.to_networkx(robot=False)) == len(world.scene)


def test_updater_on_plain_worlds(world):
    w = world.copy()
    teacup = next(n for n in w.scene.nodes if n.label == "teacup")
    assert sgdb.violations(w, f"move teacup {teacup.id}") == []
    assert sgdb.violations(w, f"pick teacup {teacup.id}")  # not near it yet
    with pytest.raises(sgdb.PreconditionError):
        sgdb.apply(w, f"pick teacup {teacup.id}")
    assert w.scene.same_as(world.scene)  # unchanged on error
    cs = sgdb.apply(w, f"move teacup {teacup.id}")
    assert cs.robot_slots and not cs.nodes
    cs = sgdb.apply(w, sgdb.Subtask.parse(f"pick teacup {teacup.id}"))
    assert w.robot.holding
    assert any(after is not None and after.blank for _, after in cs.nodes)
    d = sgdb.diff(world, w)
    assert d.robot_slots and d.nodes
    assert not sgdb.diff(w, w)
    # unchecked apply of an impossible step is still refused when the node is missing
    with pytest.raises(sgdb.PreconditionError):
        sgdb.apply(w, "pick teacup 999999", check=False)


def test_subtask():
    s = sgdb.Subtask.parse("place_to kitchen table 10")
    assert (s.action, s.label, s.object) == ("place_to", "kitchen table", 10)
    assert str(s) == "place_to kitchen table 10"
    assert s == sgdb.Subtask("place_to", "kitchen table", 10)
    assert len({s, sgdb.Subtask.parse(str(s))}) == 1
    with pytest.raises(sgdb.InvalidArgumentError):
        sgdb.Subtask("fly", "x", 1)
    assert sgdb.ACTIONS[0] == "move" and sgdb.ACTIONS[-1] == "finish" and len(sgdb.ACTIONS) == 8


def test_build_a_world_by_hand():
    g = sgdb.SceneGraph()
    g.add_node(sgdb.Node(0, "floor"))
    g.add_node(sgdb.Node(1, "room", "kitchen"))
    g.add_node(sgdb.Node(2, "large_object", "table", operations=["place_to"]))
    g.add_node(sgdb.Node(3, "small_object", "mug", color="red", operations=["pick"]))
    g.add_edge(sgdb.Edge(0, 0, 1))
    g.add_edge(sgdb.Edge(1, 1, 2, "in"))
    g.add_edge(sgdb.Edge(2, 2, 3, type="in"))
    with pytest.raises(sgdb.BadInputError):
        g.add_node(sgdb.Node(3, "small_object", "again"))
    w = sgdb.start_world(g, near=2)
    sgdb.apply(w, "pick mug 3")
    assert w.robot.held.label == "mug"
    sgdb.apply(w, "place_to table 2")
    assert not w.robot.holding


def test_goals(home):
    store, ep = home
    w0 = ep.current()
    g = sgdb.Goal.from_json('{"facts": [{"fact": "in", "object": 3, "label": "teacup", '
                            '"target": 10, "target_label": "kitchen table"}]}', w0)
    assert len(g) == 1 and g.others_unchanged and not g.empty
    assert "teacup 3" in g.describe(w0) and "kitchen table 10" in g.describe(w0)
    t = sgdb.GoalTest(g, w0)
    assert not t.satisfied(w0) and t.unmet_count(w0) == 1
    assert "teacup" in t.unmet(w0)[0]
    for s in ["move teacup 3", "pick teacup 3", "move kitchen table 10", "place_to kitchen table 10"]:
        ep.apply(s)
    w = ep.current()
    assert t.satisfied(w) and t.unmet(w) == []
    back = sgdb.goal_between(w0, w)
    assert sgdb.GoalTest(back, w0).satisfied(w)
    assert sgdb.Goal.from_json(g.to_json(w0), w0).describe(w0) == g.describe(w0)
    with pytest.raises(sgdb.InvalidArgumentError):
        sgdb.Goal.from_json('{"facts": [{"fact": "fly"}]}')
    with pytest.raises(sgdb.InvalidArgumentError):  # label does not match node 3
        sgdb.Goal.from_json('{"facts": [{"fact": "holds", "object": 3, "label": "apple"}]}', w0)
