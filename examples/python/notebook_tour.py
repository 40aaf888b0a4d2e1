"""A tour of sgdb from Python, written as notebook cells (`# %%`).

Open it in Jupyter / VS Code as a notebook, or run it start to end:

    PYTHONPATH=build/python /usr/bin/python3 examples/python/notebook_tour.py [GRID_DIR [PNG]]

GRID_DIR: a GRID-layout dataset (default: $SGDB_GRID_MINI, else
../shared/datasets/grid-mini next to the repository).  PNG: where the stage
drawing goes (default: sgdb-tour-stage.png in the temporary directory).  The
database is temporary: nothing is written into the repository.
"""

# %% Setup: where the data is, and a scratch directory for the database
import os
import pathlib
import sys
import tempfile

import sgdb

REPO = pathlib.Path(__file__).resolve().parents[2]
GRID = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else
                    os.environ.get("SGDB_GRID_MINI", str(REPO.parent / "shared" / "datasets" / "grid-mini")))
if not GRID.is_dir():
    sys.exit(f"no GRID dataset at {GRID}: pass its directory, or set SGDB_GRID_MINI")

scratch = tempfile.TemporaryDirectory(prefix="sgdb-tour-")
WORK = pathlib.Path(scratch.name)
# The drawing outlives the scratch directory, so that you can open it afterwards.
PNG = pathlib.Path(sys.argv[2] if len(sys.argv) > 2 else
                   pathlib.Path(tempfile.gettempdir()) / "sgdb-tour-stage.png")
print(f"sgdb {sgdb.__version__}; dataset {GRID}; scratch {WORK}")

# %% Import the GRID scene into a fresh database (one transaction: all or nothing)
store = sgdb.open(WORK / "tour.db")
report = store.import_grid(GRID)
print(report, f"- {report.files} files, {report.json_bytes / 1e6:.1f} MB of JSON, "
      f"{report.anomalies} ground-truth anomalies kept as written")
for scene in store.scenes():
    print(f"  scene {scene.id} '{scene.name}': {scene.nodes} nodes, {scene.tasks} tasks, "
          f"{scene.episodes} episodes")

# %% Pick a task to look at: the longest one that picks and places something
# Every imported task is an episode whose stages are the GRID files' stages.
# v_episodes is one of sgdb's plain SQL views.
episode_id, task_type, instruction, n_stages = store.sql(
    "SELECT episode_id, task_type, instruction, stages FROM v_episodes "
    "WHERE task_type LIKE '%pick%place_to%' ORDER BY stages DESC, episode_id LIMIT 1")[0]
episode = store.episode(episode_id)
print(f"episode {episode_id} ({task_type}, {n_stages} stages):\n  {instruction!r}")


# %% A helper: show rows as a pandas DataFrame when pandas is installed, as text otherwise
def show(sql, params=(), limit=None):
    """Prints the result of one query (store.sql_df with pandas, store.sql_columns without)."""
    try:
        import pandas as pd
    except ImportError:
        pd = None
    if pd is not None:
        # convert_dtypes: integer columns with NULLs stay integers (<NA>), not floats
        df = store.sql_df(sql, params).convert_dtypes()
        with pd.option_context("display.width", 160, "display.max_columns", None,
                               "display.max_colwidth", 60):
            print(df.head(limit).to_string(index=False) if limit else df.to_string(index=False))
        return df
    columns, rows = store.sql_columns(sql, params)
    print(" | ".join(columns))
    for row in rows[:limit]:
        print(" | ".join("" if v is None else str(v) for v in row))
    return rows


# %% Stage 0 with SQL: the objects of the scene and where they are
# scene_at(episode, stage) is a table-valued function: one row per node.
print(f"objects at stage 0 of episode {episode_id} (first 12):")
show("SELECT node, type, label, color, state, container_label, room_label "
     "FROM scene_at(?, 0) WHERE type IN ('large_object', 'small_object') ORDER BY node",
     (episode_id,), limit=12)
print("\nrooms and how many objects each holds:")
show("SELECT room_label AS room, count(*) AS objects FROM scene_at(?, 0) "
     "WHERE type IN ('large_object', 'small_object') GROUP BY room ORDER BY objects DESC",
     (episode_id,))

# %% Draw the stage: the scene graph as networkx, drawn as a tree, saved as a PNG
try:
    import matplotlib
    matplotlib.use("Agg")  # no display needed: we only save the figure
    import matplotlib.pyplot as plt
    import networkx as nx
except ImportError as e:
    print(f"(no drawing: {e.name} is not installed; Debian: python3-matplotlib python3-networkx)")
else:
    world = episode.stage(0)
    g = world.to_networkx(robot=False)  # nodes carry type, label, color, state, uid

    # A tidy tree: leaves side by side in depth-first order, each container
    # above the middle of its contents.  contents_of follows the `in` edges
    # whichever way GRID wrote them.
    floor = next(n for n, d in g.nodes(data=True) if d["type"] == "floor")
    pos: dict[int, tuple[float, float]] = {}
    next_leaf = [0]

    def place(node, depth):
        kids = world.scene.contents_of(node)
        for k in kids:
            place(k, depth + 1)
        x = sum(pos[k][0] for k in kids) / len(kids) if kids else next_leaf[0]
        if not kids:
            next_leaf[0] += 1
        pos[node] = (x, -depth)

    place(floor, 0)
    # The objects the task is about: what it picks and where it places it.
    steps = [s.subtask for s in episode.stages() if s.subtask is not None]
    picked_id = next(s.object for s in steps if s.action == "pick")
    goal_id = next(s.object for s in steps if s.action == "place_to")
    palette = {"floor": "black", "room": "tab:blue", "large_object": "tab:green"}
    colors = ["tab:orange" if n == picked_id else "tab:red" if n == goal_id else
              palette.get(d["type"], "lightgray") for n, d in g.nodes(data=True)]

    fig, ax = plt.subplots(figsize=(18, 7))
    nx.draw_networkx_edges(g, pos, ax=ax, arrows=False, edge_color="silver")
    nx.draw_networkx_nodes(g, pos, ax=ax, node_color=colors, node_size=50)
    for n, d in g.nodes(data=True):
        x, y = pos[n]
        if d["type"] == "room":
            ax.text(x, y + 0.12, d["label"], ha="center", fontsize=8, color="tab:blue")
        elif d["type"] != "floor":
            ax.text(x, y - 0.1, d["label"], ha="center", va="top", rotation=90, fontsize=6)
    ax.set_title(f"episode {episode_id}, stage 0: orange = the object to pick, red = where it goes")
    ax.set_ylim(-3.9, 0.4)
    ax.axis("off")
    PNG.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(PNG, dpi=110, bbox_inches="tight")
    plt.close(fig)
    print(f"drew {g.number_of_nodes()} nodes and {g.number_of_edges()} edges to {PNG}")

# %% Replay the task with SQL: the subtasks, then one object's history
# v_stages: one row per stage with the subtask executed at it.
print(f"the ground truth of episode {episode_id}:")
show("SELECT stage, cause, subtask FROM v_stages WHERE episode_id = ? ORDER BY stage", (episode_id,))

# robot_at(episode, stage): the robot graph's four slots at a stage.
print("\nthe robot at each stage (near / held / room slots):")
show("SELECT s.stage, "
     "  (SELECT label FROM robot_at(s.episode_id, s.stage) WHERE name = 'near') AS near, "
     "  (SELECT label FROM robot_at(s.episode_id, s.stage) WHERE name = 'held') AS held, "
     "  (SELECT label FROM robot_at(s.episode_id, s.stage) WHERE name = 'room') AS room "
     "FROM v_stages s WHERE s.episode_id = ? ORDER BY s.stage", (episode_id,))

# history(episode, object): one row per interval of stages in which nothing
# about the object changed; its identity follows the uid across pick/place
# (GRID gives a placed object a new node id).
picked = store.sql("SELECT object_node, object_label FROM v_stages "
                   "WHERE episode_id = ? AND action = 'pick' ORDER BY stage LIMIT 1", (episode_id,))[0]
print(f"\nhistory of the {picked[1]} (node {picked[0]} at stage 0):")
show("SELECT stage_from, stage_to, place, node, container_label, room_label "
     "FROM history(?, ?)", (episode_id, picked[0]))

# %% What each step changed: diff(episode, from_stage, to_stage)
# kind node/edge/robot, change added/removed/changed, attribute and values.
for s in episode.stages()[:-1]:
    rows = store.sql("SELECT kind, name, change, attribute, old_value, new_value "
                     "FROM diff(?, ?, ?) WHERE kind <> 'robot' OR attribute IN ('label', 'state') "
                     "OR attribute IS NULL", (episode_id, s.stage, s.stage + 1), as_dict=True)
    print(f"stage {s.stage} -> {s.stage + 1} ({s.subtask}): {len(rows)} change(s)")
    for r in rows:
        if r["change"] == "changed":
            print(f"    {r['kind']} {r['name']}: {r['attribute']} {r['old_value']!r} -> {r['new_value']!r}")
        else:
            print(f"    {r['kind']} {r['name']}: {r['change']}")

# The same net change from Python, between the first and the last stage:
net = episode.diff(0)
print(f"net, stage 0 -> {episode.latest}: {net}")

# %% Plan the instruction with the GRID planner (when this build has it)
# The planner needs LibTorch (sgdb._planner) and the GloVe vectors that
# setup.sh puts into data/glove-100d.sgv.
if not sgdb.planner_available():
    print("(no planning: this build has no planner module sgdb._planner; it needs LibTorch)")
else:
    try:
        planner = sgdb.Planner.load()
    except sgdb.Error as e:
        print(f"(no planning: the planner did not load: {type(e).__name__}: {e})")
    else:
        # A new episode that starts where the imported task starts (its stage 0).
        mine = store.new_episode(episode.scene, instruction, world=episode.stage(0))
        result = planner.plan(mine, max_steps=12)
        truth = [str(s.subtask) for s in episode.stages()]
        print(f"planned {len(result.steps)} step(s), stop={result.stop}, finished={result.finished}")
        for i, step in enumerate(result.steps):
            expected = truth[i] if i < len(truth) else "-"
            mark = "=" if str(step.subtask) == expected else "!"
            print(f"  {step.stage}: {str(step.subtask):28s} {mark} ground truth {expected}")
        # The planner is also an SQL function once loaded: the next step at any stage.
        print("plan_step in SQL, at each stage of the imported episode:")
        show("SELECT stage, subtask AS ground_truth, plan_step(episode_id, stage, NULL) AS planner "
             "FROM v_stages WHERE episode_id = ? ORDER BY stage", (episode_id,))

# %% Done
store.close()
scratch.cleanup()
print("tour done")
