"""Spark-DSG / Hydra JSON from Python, on the fixture derived from Spark-DSG's
apartment_dsg.json (tests/data/dsg/README.md)."""

import json

import pytest

import sgdb
from conftest import SOURCE

DSG = SOURCE / "tests" / "data" / "dsg"
LEGACY = DSG / "apartment_excerpt.json"
CURRENT = DSG / "apartment_v1.1.3.json"
LABELS = DSG / "uhumans2_apartment_labels.json"


def _objects(path):
    """The object nodes (NodeSymbol category 'O'; agents share layer 2 in the legacy layout)."""
    d = json.loads(path.read_text())
    return {n["id"]: n["attributes"] for n in d["nodes"] if n["id"] >> 56 == ord("O")}


def _label_names():
    return {e["label"]: e["name"] for e in json.loads(LABELS.read_text())["label_names"]}


def test_load_maps_objects_rooms_and_labels():
    g, report, ids = sgdb.dsg_load(LEGACY, labels=LABELS)
    objs = _objects(LEGACY)
    assert report["rooms"] == 1
    assert report["large"] + report["small"] == len(objs)
    assert report["dropped"].get("places", 0) > 0
    assert set(objs) <= set(ids)
    names = _label_names()
    for dsg_id, a in objs.items():
        n = g.node(ids[dsg_id])
        assert n.type in ("large_object", "small_object")
        assert n.label == names[a["semantic_label"]]
        # the DSG position is kept, then the box
        assert n.position[:3] == pytest.approx(a["position"])
        assert len(n.position) in (9, 13)
        assert g.room_of(n.id) is not None
    assert g.node(0).type == "floor"


def test_both_layouts_give_one_scene():
    a, _, _ = sgdb.dsg_load(LEGACY, labels=LABELS)
    b, rep, _ = sgdb.dsg_load(str(CURRENT), labels=_label_names())
    assert "1.1" in rep["format"]
    assert a.same_as(b)
    c, _, _ = sgdb.dsg_load(CURRENT.read_text(), labels=str(LABELS))
    assert c.same_as(a)


def test_round_trip_sgdb_dsg_sgdb():
    g, _, _ = sgdb.dsg_load(LEGACY, labels=LABELS)
    text = sgdb.dsg_dump(g)
    back, _, _ = sgdb.dsg_load(text)
    assert back.same_as(g)


def test_round_trip_dsg_store_dsg(tmp_path):
    """DSG -> store -> DSG keeps ids, positions, boxes and labels of the mapped nodes."""
    with sgdb.open(tmp_path / "d.db") as s:
        info, report, ids = s.import_dsg(LEGACY, "apartment", labels=LABELS)
        assert info.name == "apartment" and info.nodes == len(s.blueprint("apartment"))
        out = tmp_path / "out.json"
        text = s.export_dsg(out, scene="apartment", labels=LABELS)
        assert out.read_text() == text
        ep = s.new_episode("apartment", near=ids[next(iter(_objects(LEGACY)))])
        stage_text = s.export_dsg(episode=ep.id)
    exported = {n["id"]: n["attributes"] for n in json.loads(text)["nodes"] if n["id"] >> 56 == ord("O")}
    src = _objects(LEGACY)
    assert set(exported) == set(src)
    for k, a in src.items():
        e = exported[k]
        assert e["position"] == pytest.approx(a["position"])
        assert e["semantic_label"] == a["semantic_label"]
        assert e["bounding_box"]["dimensions"] == pytest.approx(
            [hi - lo for lo, hi in zip(a["bounding_box"]["min"], a["bounding_box"]["max"])], abs=1e-6)
    assert json.loads(stage_text)["nodes"]


def test_bad_dsg_input(tmp_path):
    with pytest.raises(sgdb.BadInputError):
        sgdb.dsg_load("{not json")
    with pytest.raises(sgdb.BadInputError, match="nodes"):
        sgdb.dsg_load('{"edges": []}')
    with pytest.raises(sgdb.NotFoundError):
        sgdb.dsg_load(tmp_path / "missing.json")
    with pytest.raises(sgdb.InvalidArgumentError):
        sgdb.dsg_load(LEGACY, labels={"five": 5})
    with sgdb.open(tmp_path / "e.db") as s:
        with pytest.raises(sgdb.BadInputError):
            s.import_dsg('{"nodes": [{"id": 1}]}', "broken")
        assert s.scenes() == []
        with pytest.raises(sgdb.InvalidArgumentError):
            s.export_dsg()
