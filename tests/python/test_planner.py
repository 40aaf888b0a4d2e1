"""sgdb.Planner: predict, featurize, plan, plan_step, and plan_step in SQL."""

import json
import math
import threading

import pytest

import sgdb

TEACUP = "Please help me take the teacup from the dining table to the kitchen table"


def test_load_errors(tmp_path):
    if not sgdb.planner_available():
        pytest.skip("no planner in this build")
    with pytest.raises(sgdb.NotFoundError, match="nope.pt"):
        sgdb.Planner.load(tmp_path / "nope.pt")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(sgdb.ModelError):
        sgdb.Planner.load(bad)


def test_info(planner):
    i = planner.info
    assert i["path"].endswith(".pt") and i["max_words"] > 0 and isinstance(i["config"], dict)


def test_predict(planner, home):
    np = pytest.importorskip("numpy")
    store, ep = home
    w = ep.current()
    p = planner.predict(w, TEACUP)
    assert p.action_log_probs.shape == (8,)
    assert math.isclose(float(np.exp(p.action_log_probs).sum()), 1.0, rel_tol=1e-4)
    assert p.object_ids.shape == p.object_log_probs.shape
    assert math.isclose(float(np.exp(p.object_log_probs).sum()), 1.0, rel_tol=1e-4)
    assert set(p.object_ids.tolist()) <= {n.id for n in w.scene.nodes}
    best = int(p.object_ids[p.object_log_probs.argmax()])
    a = sgdb.ACTIONS[int(p.action_log_probs.argmax())]
    assert p.subtask.action == a
    if a != "finish":
        assert p.subtask.object == best
    assert 0 < p.probability(p.subtask) <= 1
    feas = p.best_feasible(w)
    assert feas is not None and sgdb.violations(w, feas) == []
    batch = planner.predict_batch([(w, TEACUP), (w, "Go to the sofa")])
    assert str(batch[0].subtask) == str(p.subtask)
    assert np.allclose(batch[0].action_log_probs, p.action_log_probs, atol=1e-5)


def test_featurize(planner, home):
    np = pytest.importorskip("numpy")
    store, ep = home
    x = planner.featurize(ep.current(), TEACUP)
    d = x["instruction"].shape[0]
    assert x["words"].shape[1] == d and x["words"].shape[0] >= 1
    assert x["robot"].shape[0] == 4 and x["robot"].shape[1] == x["scene"].shape[1]
    n = x["scene"].shape[0]
    assert x["scene_adj"].shape == (n, n) and x["scene_adj"].dtype == np.bool_
    assert np.array_equal(x["scene_adj"], x["scene_adj"].T)
    assert x["scene_adj"].diagonal().all()


def test_plan_reaches_the_kitchen_table(planner, home):
    store, ep = home
    seen = []
    r = planner.plan(ep, on_step=lambda s: seen.append((str(s.subtask), ep.latest)))
    assert r.finished and r.stop == "finished"
    subs = [str(s) for s in r.subtasks]
    assert len(seen) == len(r.steps)
    w = ep.current()
    teacup = next(n for n in w.scene.nodes if n.label == "teacup")
    table = w.scene.container_of(teacup.id)
    assert w.scene.node(table).label == "kitchen table", subs
    assert ep.finished
    j = json.loads(r.to_json())
    assert j["finished"] is True and j["subtasks"] == subs
    with pytest.raises(sgdb.InvalidArgumentError, match="already finished"):
        planner.plan(ep)
    with pytest.raises(sgdb.InvalidArgumentError, match="unknown search option"):
        planner.plan(store.new_episode("home", near=20), TEACUP, max_stepz=3)
    with pytest.raises(sgdb.InvalidArgumentError, match="unknown loop option"):
        planner.plan(store.new_episode("home", near=20), TEACUP, greedy=True, max_stepz=3)
    with pytest.raises(sgdb.InvalidArgumentError, match="beam must be at least 1"):
        planner.plan(store.new_episode("home", near=20), TEACUP, beam=0)


def test_plan_searches_toward_the_goal_it_read(planner, home):
    """The default plan is a search toward the goal read from the words: the
    goal is stored with the episode (goal_of in SQL) and finished means it holds."""
    store, ep = home
    r = planner.plan(ep, "Take the teacup to the kitchen table")
    assert r.searches >= 1 and r.expansions > 0
    assert r.goal_met is True and r.goal_unmet == []
    assert r.masked == 0 and r.undo_avoided == 0  # the search uses no loop rule
    rows = store.sql("SELECT fact, label, target_label FROM goal_of(?)", (ep.id,))
    assert ("in", "teacup", "kitchen table") in [tuple(x) for x in rows], rows
    # Without a reader and without a goal, the search plans from the words alone.
    ep2 = store.new_episode("home", near=20)
    r2 = planner.plan(ep2, "Take the teacup to the kitchen table", goal_reader="none")
    assert r2.goal_met is None and r2.searches >= 1
    assert store.sql("SELECT count(*) FROM goal_of(?)", (ep2.id,)) == [(0,)]


def test_plan_greedy_is_the_loop_with_rules(planner, home):
    store, ep = home
    r = planner.plan(ep, TEACUP, greedy=True)
    assert r.searches == 0 and r.expansions == 0
    assert r.finished and r.goal_met is None


def test_plan_step_for_a_robot(planner, home):
    store, ep = home
    for _ in range(12):
        step = planner.plan_step(ep)
        assert step.subtask is not None and 0 < step.confidence <= 1
        assert step.stage == ep.latest
        if step.finish:
            ep.apply(step.subtask)
            break
        ep.apply(step.subtask)
    assert ep.finished
    w = ep.current()
    teacup = next(n for n in w.scene.nodes if n.label == "teacup")
    assert w.scene.node(w.scene.container_of(teacup.id)).label == "kitchen table"


def test_plan_step_apply_and_sql(planner, home):
    store, ep = home
    step = planner.plan_step(store, ep.id, apply=True)
    assert ep.latest == 1 and str(ep.stages()[0].subtask) == str(step.subtask)
    # plan_step() in SQL answers with the loaded planner
    [(text,)] = store.sql("SELECT plan_step(?, NULL, NULL)", (ep.id,))
    sgdb.Subtask.parse(text)


def test_predict_from_threads(planner, home):
    store, ep = home
    w = ep.current()
    ref = str(planner.predict(w, TEACUP).subtask)
    out = []
    ts = [threading.Thread(target=lambda: out.append(str(planner.predict(w, TEACUP).subtask)))
          for _ in range(4)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert out == [ref] * 4


def test_plan_says_what_it_did_not_do(planner, home):
    """Honest answers: a confidence per step, doubtful steps, and the named
    objects no step touched (here after a step limit of one subtask)."""
    store, ep = home
    r = planner.plan(ep, "Take the teacup to the kitchen table", max_steps=1)
    assert r.stop == "step limit" or r.finished
    for s in r.steps:
        assert 0 <= s.confidence <= 1 and 0 <= s.top_confidence <= 1
    assert r.doubtful == [i for i, s in enumerate(r.steps) if s.top_confidence < 0.5]
    done = {s.subtask.label for s in r.steps if s.subtask.action != "finish"}
    assert r.untouched == [x for x in ("teacup", "kitchen table") if x not in done]
    assert r.untouched  # one subtask cannot touch both
    j = json.loads(r.to_json())
    assert j["untouched"] == r.untouched and len(j["confidence"]) == len(r.steps)
