#!/usr/bin/env python3
"""Python package overhead against C++ (issue targets: store.sql on scene_at of
an 81-node stage <= 2x the C++ time; episode.apply <= 2x).

    PYTHONPATH=build/python /usr/bin/python3 python/bench/bench_python.py \\
        --sgdb build/cli/sgdb --scene-dir ../shared/datasets/grid-mini

The C++ side is `sgdb bench --only query_scene_at,apply_commit`: scene_at(E, 10)
of a 10-stage random episode (p50 of 500, statement prepared once) and one
random executable subtask applied and committed (p50 of 300) on the first
scene of --scene-dir.  The Python side does the same work through `sgdb`:
store.sql("SELECT * FROM scene_at(?, ?)") (which prepares the statement on
every call and builds a tuple per row) and episode.apply(subtask).  Also
reports `import sgdb` time (fresh interpreters, without the planner) and
sgdb.Planner.load() + one predict.
"""

import argparse
import json
import os
import random
import statistics
import subprocess
import sys
import tempfile
import time


def p50(xs):
    return statistics.median(xs)


def executable(sgdb, w, grow):
    out = []
    for n in w.scene.nodes:
        for a in sgdb.ACTIONS[:-1]:
            if not grow and a in ("pick", "place_to"):
                continue
            label = n.label if n.type != "floor" else "floor"
            if n.blank:
                continue
            s = sgdb.Subtask(a, label, n.id)
            if not sgdb.violations(w, s):
                out.append(s)
    return out


def start_near_first_large(sgdb, bp):
    first = next((n.id for n in bp.nodes if n.type == "large_object"), None)
    return sgdb.start_world(bp, near=first)


def import_time(runs=7):
    code = "import time; t = time.perf_counter(); import sgdb; print(time.perf_counter() - t)"
    xs = []
    for _ in range(runs):
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True, env=os.environ)
        xs.append(float(out.stdout))
    return p50(xs)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sgdb", default="build/cli/sgdb")
    ap.add_argument("--scene-dir", default="../shared/datasets/grid-mini")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    import sgdb

    cpp = {}
    out = subprocess.run([args.sgdb, "bench", "--only", "query_scene_at,apply_commit", "--json",
                          "--stages", "100", "--scene-dir", args.scene_dir],
                         capture_output=True, text=True, check=True)
    for line in out.stdout.splitlines():
        line = line.strip()
        if line.startswith("{"):
            j = json.loads(line)
            cpp[j.get("name") or j.get("bench")] = j

    scenes = sorted(f for f in os.listdir(args.scene_dir) if f.endswith(".scene_graph.json"))
    bp = sgdb.SceneGraph.read(os.path.join(args.scene_dir, scenes[0]))
    rng = random.Random(1)
    with tempfile.TemporaryDirectory() as tmp:
        store = sgdb.open(os.path.join(tmp, "b.db"))
        store.add_scene("bench", bp)
        # scene_at of stage 10 of a 10-stage random episode
        ep = store.new_episode("bench", world=start_near_first_large(sgdb, bp))
        for _ in range(10):
            ep.apply(rng.choice(executable(sgdb, ep.current(), grow=False)))
        q = "SELECT * FROM scene_at(?, ?)"
        rows = store.sql(q, (ep.id, 10))
        xs = []
        for _ in range(500):
            t = time.perf_counter()
            store.sql(q, (ep.id, 10))
            xs.append((time.perf_counter() - t) * 1e6)
        py_scene_at = p50(xs)
        # apply + commit
        ep2 = store.new_episode("bench", world=start_near_first_large(sgdb, bp))
        w = ep2.current()
        xs = []
        for _ in range(300):
            s = rng.choice(executable(sgdb, w, grow=True))
            t = time.perf_counter()
            ep2.apply(s)
            xs.append((time.perf_counter() - t) * 1e6)
            sgdb.apply(w, s)
        py_apply = p50(xs)
        store.close()

    c_scene_at = cpp["query_scene_at"]["short_episode_stage_10"]["p50_us"]
    c_apply = cpp["apply_commit"]["latency"]["p50_us"]
    res = {
        "nodes": len(rows),
        "scene_at_us": {"python": py_scene_at, "cpp": c_scene_at, "ratio": py_scene_at / c_scene_at},
        "apply_us": {"python": py_apply, "cpp": c_apply, "ratio": py_apply / c_apply},
        "import_sgdb_ms": import_time() * 1e3,
    }
    if sgdb.planner_available():
        t = time.perf_counter()
        pl = sgdb.Planner.load()
        res["planner_load_ms"] = (time.perf_counter() - t) * 1e3
        w = start_near_first_large(sgdb, bp)
        pl.predict(w, "warm up")
        xs = []
        for _ in range(20):
            t = time.perf_counter()
            pl.predict(w, "Bring the mug to the kitchen table")
            xs.append((time.perf_counter() - t) * 1e3)
        res["predict_ms"] = p50(xs)
    if args.json:
        print(json.dumps(res))
    else:
        print(f"scene_at ({res['nodes']} nodes) p50: python {py_scene_at:.0f} us, C++ {c_scene_at:.0f} us "
              f"({res['scene_at_us']['ratio']:.2f}x; target <= 2x)")
        print(f"apply + commit p50: python {py_apply:.0f} us, C++ {c_apply:.0f} us "
              f"({res['apply_us']['ratio']:.2f}x; target <= 2x)")
        print(f"import sgdb: {res['import_sgdb_ms']:.0f} ms (p50 of 7 fresh interpreters; target <= 300 ms)")
        if "planner_load_ms" in res:
            print(f"sgdb.Planner.load(): {res['planner_load_ms']:.0f} ms (LibTorch + model + GloVe); "
                  f"predict p50 {res['predict_ms']:.1f} ms")


if __name__ == "__main__":
    main()
