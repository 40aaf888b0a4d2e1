#!/usr/bin/env python3
"""Checks the out-of-distribution task files of this folder.

    PYTHONPATH=build/python /usr/bin/python3 tests/data/ood/validate.py tests/data/ood/*.tasks.json

For every task file: builds its scene (a GRID file beside the task file, the
grid-mini scene under $SGDB_GRID_MINI -- skipped with a message when absent --,
or a Spark-DSG file converted with sgdb.dsg_load), checks every task's fields
and every goal label against the start world, replays the ground-truth
"solution" in an in-memory store (an episode started at the task's near /
holding, profile "strict": no picking from or placing into a closed
container), and checks the goal facts on the final world here in Python,
matching objects by uid:

  in(object, target)  the object's node in the final world has the target as
                      its container (uids of the start world's nodes)
  holds / hand_empty  the robot's held slot
  state(object, s)    "open" / "closed" against revolute_* / longitudinal_*
  near / room         the robot's near / room slot
  others_unchanged    every other object keeps its container and state, and
                      an object held at the start stays held unless a fact
                      names it

Prints per file the task count, a histogram of tags and every failure; exits
1 on any failure.
"""
import collections
import json
import os
import sys

try:
    import sgdb
except ImportError:
    sys.exit("validate.py: cannot import sgdb; run with PYTHONPATH=build/python")

TAGS = {
    "label-only", "synonym", "polite", "terse", "from-to", "pronoun", "relative-clause",
    "room-ref", "go-to", "container", "multi-goal", "typo", "destination-colour-word", "spatial",
}
FACTS = {"in", "holds", "hand_empty", "state", "near", "room"}
FACT_KEYS = {"fact", "object", "label", "target", "target_label", "state", "part"}
TASK_KEYS = {"id", "instruction", "near", "holding", "tags", "goal", "solution"}


def grid_mini_dir():
    d = os.environ.get("SGDB_GRID_MINI")
    if d:
        return d
    here = os.path.dirname(os.path.abspath(__file__))
    # tests/data/ood -> repository -> ../shared/datasets/grid-mini
    guess = os.path.join(here, "..", "..", "..", "..", "shared", "datasets", "grid-mini")
    return os.path.normpath(guess)


def load_scene(store, name, scene, base):
    """Adds the scene to the store; returns a message when it must be skipped."""
    if set(scene) == {"grid"}:
        store.add_scene(name, sgdb.SceneGraph.read(os.path.join(base, scene["grid"])))
    elif set(scene) == {"grid_mini"}:
        path = os.path.join(grid_mini_dir(), scene["grid_mini"])
        if not os.path.exists(path):
            return "grid-mini scene %s not found (set SGDB_GRID_MINI)" % path
        store.add_scene(name, sgdb.SceneGraph.read(path))
    elif set(scene) == {"dsg", "labels"}:
        g, _report, _ids = sgdb.dsg_load(os.path.join(base, scene["dsg"]),
                                         labels=os.path.join(base, scene["labels"]))
        store.add_scene(name, g)
    else:
        raise ValueError("scene must be {grid}, {grid_mini} or {dsg, labels}: %r" % scene)
    return None


def label(n):
    return n.label if n.label else n.type


def live(world):
    """uid -> node of every non-blank scene node with a uid."""
    return {n.uid: n for n in world.scene.nodes if n.uid and not n.blank}


def container_uid(world, node):
    c = world.scene.container_of(node.id)
    return world.scene.node(c).uid if c is not None else None


def state_matches(actual, wanted):
    if wanted == "open":
        return actual in ("revolute_open", "longitudinal_open")
    if wanted == "closed":
        return actual in ("revolute_close", "longitudinal_close")
    return actual == wanted


def check_task(store, name, t, ids_seen):
    errs = []
    missing = {"id", "instruction", "near", "holding", "tags", "goal", "solution"} - set(t)
    if missing:
        return ["missing fields %s" % sorted(missing)]
    if set(t) - TASK_KEYS:
        errs.append("unknown fields %s" % sorted(set(t) - TASK_KEYS))
    if t["id"] in ids_seen:
        errs.append("duplicate id")
    ids_seen.add(t["id"])
    if not isinstance(t["instruction"], str) or not t["instruction"].strip():
        errs.append("empty instruction")
    bad_tags = set(t["tags"]) - TAGS
    if bad_tags:
        errs.append("unknown tags %s" % sorted(bad_tags))
    if not t["solution"] or t["solution"][-1] != "finish floor 0":
        errs.append("solution must end with 'finish floor 0'")
    try:
        ep = store.new_episode(name, t["instruction"], near=t["near"], holding=t["holding"],
                               profile="strict")
    except sgdb.Error as e:
        return errs + ["cannot start: %s" % e]
    start = ep.stage(0)
    held0 = start.robot.held.uid if start.robot.holding else 0
    if t["holding"] is not None and held0 == 0:
        errs.append("holding %s but the start hand is empty" % t["holding"])

    def ref(fact, key, lkey):
        """uid of the start-world node a fact names, checking its label."""
        v = fact.get(key)
        if v == "held":
            if not held0:
                errs.append("%s 'held' but the robot holds nothing" % key)
                return 0
            lab = start.robot.held.label
            uid = held0
        else:
            n = start.scene.find_node(v) if isinstance(v, int) else None
            if n is None or n.blank or not n.uid:
                errs.append("%s %r is not an object of the start world" % (key, v))
                return 0
            lab, uid = label(n), n.uid
        if lkey not in fact:
            errs.append("fact %s without %s" % (fact.get("fact"), lkey))
        elif fact[lkey] != lab:
            errs.append("%s %r is '%s', not '%s'" % (key, v, lab, fact[lkey]))
        return uid

    goal = t["goal"]
    if set(goal) - {"facts", "others_unchanged"} or not goal.get("facts"):
        errs.append("goal must have facts (and optionally others_unchanged)")
        return errs
    facts = []
    for f in goal["facts"]:
        k = f.get("fact")
        if k not in FACTS:
            errs.append("unknown fact %r" % k)
            continue
        if set(f) - FACT_KEYS:
            errs.append("unknown keys %s in fact %s" % (sorted(set(f) - FACT_KEYS), k))
        r = {"fact": k}
        if k != "hand_empty":
            r["uid"] = ref(f, "object", "label")
        if k == "in":
            r["target"] = ref(f, "target", "target_label")
        if k == "state":
            r["state"] = f.get("state")
            n = start.scene.find_node(f["object"]) if isinstance(f["object"], int) else None
            if n is None or not n.state:
                errs.append("state fact on %r, which has no state" % f["object"])
        if k == "room":
            n = start.scene.find_node(f["object"])
            if n is None or n.type != "room":
                errs.append("room fact on %r, which is not a room" % f["object"])
        facts.append(r)
    if errs:
        return errs

    for i, s in enumerate(t["solution"]):
        try:
            ep.apply(s)
        except sgdb.Error as e:
            return errs + ["solution step %d '%s': %s" % (i, s, e)]
    end = ep.current()
    now = live(end)
    hand = end.robot.held.uid if end.robot.holding else 0
    for r in facts:
        k = r["fact"]
        if k == "in":
            n = now.get(r["uid"])
            ok = n is not None and container_uid(end, n) == r["target"]
        elif k == "holds":
            ok = hand == r["uid"]
        elif k == "hand_empty":
            ok = hand == 0
        elif k == "state":
            n = now.get(r["uid"])
            ok = n is not None and state_matches(n.state, r["state"])
        elif k == "near":
            ok = end.robot.near.uid == r["uid"] and not end.robot.near.blank
        else:  # room
            ok = end.robot.room.uid == r["uid"] and not end.robot.room.blank
        if not ok:
            errs.append("goal fact %s not met after the solution" % k)

    if goal.get("others_unchanged", True):
        moved = {r["uid"] for r in facts if r["fact"] in ("in", "holds")}
        stated = {r["uid"] for r in facts if r["fact"] == "state"}
        hand_named = any(r["fact"] in ("holds", "hand_empty") or
                         (r["fact"] == "in" and r["uid"] == held0) for r in facts)
        for uid, n in live(start).items():
            if n.type in ("floor", "room"):
                continue
            m = now.get(uid)
            if m is None:
                if hand == uid and uid in moved:
                    continue
                errs.append("%s %d is gone from the scene (in hand: %s)" % (label(n), n.id, hand == uid))
                continue
            if uid not in moved and container_uid(end, m) != container_uid(start, n):
                errs.append("%s %d was moved, and no fact asks for it" % (label(n), n.id))
            if uid not in stated and m.state != n.state:
                errs.append("%s %d is %s, was %s" % (label(n), n.id, m.state, n.state))
        if held0 and not hand_named and hand != held0:
            errs.append("the robot should still hold what it held")
    return errs


def main(paths):
    if not paths:
        sys.exit("usage: validate.py FILE.tasks.json ...")
    failed = 0
    total = 0
    all_tags = collections.Counter()
    for path in paths:
        with open(path) as fh:
            doc = json.load(fh)
        name = doc.get("name", os.path.basename(path))
        base = os.path.dirname(os.path.abspath(path))
        store = sgdb.open(":memory:")
        try:
            skip = load_scene(store, name, doc["scene"], base)
        except (sgdb.Error, ValueError, OSError) as e:
            print("%s: FAIL cannot build the scene: %s" % (path, e))
            failed += 1
            continue
        if skip:
            print("%s: SKIPPED: %s" % (path, skip))
            continue
        tags = collections.Counter()
        bad = []
        ids = set()
        for t in doc["tasks"]:
            for tag in t.get("tags", []):
                tags[tag] += 1
            try:
                errs = check_task(store, name, t, ids)
            except Exception as e:  # a malformed task must not stop the others
                errs = ["%s: %s" % (type(e).__name__, e)]
            if errs:
                bad.append((t.get("id"), errs))
        total += len(doc["tasks"])
        all_tags.update(tags)
        print("%s: %d tasks, %d failed" % (path, len(doc["tasks"]), len(bad)))
        print("  tags: " + ", ".join("%s %d" % kv for kv in sorted(tags.items())))
        for tid, errs in bad:
            for e in errs:
                print("  FAIL %s: %s" % (tid, e))
        failed += len(bad)
    print("all: %d tasks, %d failed" % (total, failed))
    print("  tags: " + ", ".join("%s %d" % kv for kv in sorted(all_tags.items())))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
