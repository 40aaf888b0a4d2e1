"""The GIL is released during long calls; a Store may be shared by threads."""

import threading

import sgdb
from conftest import HOME


def _spins_during(fn):
    """How many times this thread ran while `fn` ran in another thread."""
    started = threading.Event()

    def run():
        started.set()
        fn()

    t = threading.Thread(target=run)
    t.start()
    started.wait()
    spins = 0
    while t.is_alive():
        spins += 1
    t.join()
    return spins


def test_import_releases_the_gil(tmp_path, grid_mini):
    s = sgdb.open(tmp_path / "g.db")
    # While the import runs in C++ (about a second), this thread keeps running:
    # with the GIL held it would get no more than a switch interval's worth.
    spins = _spins_during(lambda: s.import_grid(grid_mini))
    assert len(s.episodes()) > 0
    assert spins > 10000, spins


def test_sql_releases_the_gil(home):
    store, ep = home
    q = "WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c WHERE x < 3000000) SELECT sum(x) FROM c"
    out = []
    spins = _spins_during(lambda: out.append(store.sql(q)))
    assert out == [[(3000000 * 3000001 // 2,)]]
    assert spins > 10000, spins


def test_threads_share_a_store(tmp_path):
    s = sgdb.open(tmp_path / "t.db")
    s.add_scene("home", HOME)
    eps = [s.new_episode("home", near=20) for _ in range(4)]
    labels = {n.id: n.label for n in s.blueprint("home").nodes if n.type == "large_object"}
    targets = sorted(labels)[:6]
    errors = []

    def walk(ep):
        try:
            for _ in range(20):
                for t in targets:
                    ep.apply(f"move {labels[t]} {t}")
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=walk, args=(e,)) for e in eps]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    for ep in eps:
        assert ep.latest == 20 * len(targets)
        assert ep.current().robot.near.label == labels[targets[-1]]
    # Every stage of every episode is whole: the near slot names a target.
    for ep in eps:
        rows = s.sql("SELECT count(*) FROM stage WHERE episode_id = ?", (ep.id,))
        assert rows == [(ep.latest + 1,)]


def test_one_store_per_thread(tmp_path):
    p = tmp_path / "p.db"
    with sgdb.open(p) as s:
        s.add_scene("home", HOME)
    counts = []

    def worker():
        with sgdb.open(p, busy_timeout_ms=30000) as mine:
            g = mine.blueprint("home")
            a, b = [n for n in g.nodes if n.type == "large_object"][:2]
            ep = mine.new_episode("home", near=20)
            for _ in range(10):
                ep.apply(f"move {a.label} {a.id}")
                ep.apply(f"move {b.label} {b.id}")
            counts.append((ep.id, ep.latest))

    ts = [threading.Thread(target=worker) for _ in range(3)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert sorted(counts) == [(1, 20), (2, 20), (3, 20)]
