"""Fixtures of the sgdb Python package's tests (run by ctest as test_python)."""

import os
import pathlib

import pytest

import sgdb

SOURCE = pathlib.Path(os.environ.get("SGDB_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
HOME = SOURCE / "examples" / "data" / "home" / "scene.1.scene_graph.json"
GRID_MINI = pathlib.Path(os.environ.get("SGDB_GRID_MINI", SOURCE.parent / "shared" / "datasets" / "grid-mini"))
GLOVE = SOURCE / "data" / "glove-100d.sgv"
MODEL = SOURCE / "planner" / "models" / "grid-default.pt"


@pytest.fixture
def grid_mini():
    if not (GRID_MINI / "scene.2.instr.json").is_file():
        pytest.skip(f"the shared GRID scene is not at {GRID_MINI} (set SGDB_GRID_MINI)")
    return GRID_MINI


@pytest.fixture
def store(tmp_path):
    s = sgdb.open(tmp_path / "world.db")
    yield s
    s.close()


@pytest.fixture
def home(store):
    """A store with the bundled home scene and an episode near node 20."""
    store.add_scene("home", HOME)
    ep = store.new_episode("home", "Please help me take the teacup from the dining table "
                           "to the kitchen table", near=20)
    return store, ep


@pytest.fixture(scope="session")
def mini_db(tmp_path_factory):
    """grid-mini imported once (session), opened read-only by the tests that use it."""
    if not (GRID_MINI / "scene.2.instr.json").is_file():
        pytest.skip(f"the shared GRID scene is not at {GRID_MINI} (set SGDB_GRID_MINI)")
    path = tmp_path_factory.mktemp("mini") / "mini.db"
    with sgdb.open(path) as s:
        s.import_grid(GRID_MINI)
    return path


@pytest.fixture(scope="session")
def planner():
    if not sgdb.planner_available():
        pytest.skip("this build has no planner (sgdb._planner)")
    if not GLOVE.is_file():
        pytest.skip(f"no GloVe vectors at {GLOVE} (setup.sh prepares them)")
    if not MODEL.is_file():
        pytest.skip(f"no shipped model at {MODEL}")
    return sgdb.Planner.load()
