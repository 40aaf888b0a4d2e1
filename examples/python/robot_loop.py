"""A robot-side planning loop: the robot asks sgdb for one subtask at a time,
executes it, and tells the database what happened, including what a person
did meanwhile.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/robot_loop.py \
        [--steps 15] [--db PATH] [--to "coffee table"] [--no-person]

The bundled home scene (examples/data/home), the robot starting near the sofa
(node 20), the instruction of the GRID paper's simulation demo.  While the
robot is on its way to the teacup, a person carries the teacup to the coffee
table: the robot observes the changed world (Episode.observe) and the planner
re-plans from the observed stage.  At the end the episode's history is read
back with SQL.
"""

import argparse
import pathlib
import sys
import tempfile

import sgdb

REPO = pathlib.Path(__file__).resolve().parents[2]
HOME = REPO / "examples" / "data" / "home" / "scene.1.scene_graph.json"
INSTRUCTION = "Please help me take the teacup from the dining table to the kitchen table"
OBJECT, GOAL = "teacup", "kitchen table"  # what the instruction moves, and where to
START_NEAR = 20  # the sofa, in the living room

ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
ap.add_argument("--steps", type=int, default=15, help="stop after this many planning rounds (default 15)")
ap.add_argument("--db", help="database file (default: a temporary one)")
ap.add_argument("--to", default="coffee table",
                help="where the person puts the teacup (default: the coffee table)")
ap.add_argument("--no-person", action="store_true", help="nobody interferes (for comparison)")
args = ap.parse_args()

# ---- the planner -----------------------------------------------------------------------
if not sgdb.planner_available():
    print("This build has no planner (sgdb._planner, which needs LibTorch): nothing to plan with.")
    sys.exit(0)
try:
    planner = sgdb.Planner.load()
except sgdb.Error as e:
    print(f"The planner did not load ({type(e).__name__}: {e}); nothing to plan with.")
    sys.exit(0)

# ---- the database and the episode --------------------------------------------------------
scratch = tempfile.TemporaryDirectory(prefix="sgdb-robot-")
store = sgdb.open(args.db or pathlib.Path(scratch.name) / "robot.db")
if not any(s.name == "home" for s in store.scenes()):
    store.add_scene("home", HOME)
if not any(n.label == args.to for n in store.blueprint("home").nodes):
    sys.exit(f"--to: the home scene has no '{args.to}'")
episode = store.new_episode("home", INSTRUCTION, near=START_NEAR)
print(f"episode {episode.id}: {INSTRUCTION!r}")
print(f"  start: {episode.current().robot}")


# ---- the world outside the robot -----------------------------------------------------------
def find(world, label):
    """The scene node with this label (None when there is none)."""
    return next((n for n in world.scene.nodes if n.label == label), None)


def as_slot(node, slot):
    """A copy of scene node `node` to put into robot slot `slot` (keeps the slot's id)."""
    copy = sgdb.Node(slot.id, node.type, node.label, node.color, node.state, node.operations,
                     node.position)
    copy.uid = node.uid
    return copy


def person_moves(world, what, where):
    """The world after a person carried object `what` onto `where`.

    The person's hands are modelled with the updater on a copy of the scene
    (sgdb.apply on an empty-handed "person" in the same scene), so that the
    observed scene is one GRID's rules could give: the object's old node is
    left blank and it reappears on `where` with a new id and the same uid.
    GRID's place_to keeps only the colour and the label of a placed object;
    a teacup a person put down can still be picked up, so its operations come
    back.  The robot itself did not move: its slots stay, except that a robot
    that was near the object is now near the object's old container."""
    obj, dest = find(world, what), find(world, where)
    hands = sgdb.start_world(world.scene)
    for step in (f"move {obj.label} {obj.id}", f"pick {obj.label} {obj.id}",
                 f"move {dest.label} {dest.id}", f"place_to {dest.label} {dest.id}"):
        sgdb.apply(hands, step)
    placed = hands.scene.node(max(n.id for n in hands.scene.nodes))  # the appended node
    placed.operations, placed.position = obj.operations, obj.position
    hands.scene.replace_node(placed)
    observed = sgdb.World(world.robot, hands.scene)
    if observed.robot.near.uid == obj.uid:
        container = world.scene.node(world.scene.container_of(obj.id))
        observed.robot.near = as_slot(container, observed.robot.near)
    return observed


def execute(subtask):
    """The robot's own controller would run here; this one only says what it does."""
    print(f"    robot: {subtask.action} {subtask.label} ({subtask.object})")


# ---- the loop: plan one step, execute it, record it ---------------------------------------
disturbed = False
for _ in range(args.steps):
    step = planner.plan_step(episode)
    if step.subtask is None:
        print(f"stage {step.stage}: nothing executable; stopping")
        break
    print(f"stage {step.stage}: plan {step.subtask}  (p={step.confidence:.2f}"
          f"{', the network said ' + str(step.network_choice) if step.masked else ''})")

    # On its way to the object, a person takes the object somewhere else.
    if (not disturbed and not args.no_person and step.subtask.action in ("move", "pick")
            and step.subtask.label == OBJECT):
        disturbed = True
        stage = episode.observe(person_moves(episode.current(), OBJECT, args.to))
        moved = find(episode.current(), OBJECT)
        print(f"  ! a person carried the {OBJECT} to the {args.to} "
              f"(now node {moved.id}); observed as stage {stage}; re-planning")
        continue  # the planned step is stale: plan again from the observed stage

    execute(step.subtask)
    result = episode.apply(step.subtask)  # checks the preconditions, writes the next stage
    if result.finished:
        print(f"stage {result.stage}: finished")
        break
else:
    print(f"stopped after {args.steps} planning rounds without finishing")

# ---- what the database recorded -------------------------------------------------------------
print("\nthe episode's stages and the subtask executed at each (SQL: v_stages):")
for stage, cause, subtask in store.sql(
        "SELECT stage, cause, subtask FROM v_stages WHERE episode_id = ? ORDER BY stage",
        (episode.id,)):
    print(f"  {stage:2d}  {cause:11s}  {subtask or ''}")

# history() follows the object's identity (uid) across the person's move and the robot's.
first = find(episode.stage(0), OBJECT)
print(f"\nwhere the {OBJECT} was (SQL: history({episode.id}, {first.id})):")
for r in store.sql("SELECT stage_from, stage_to, place, node, container_label, room_label "
                   "FROM history(?, ?)", (episode.id, first.id), as_dict=True):
    until = "now" if r["stage_to"] is None else f"stage {r['stage_to']}"
    where = (f"on the {r['container_label']} (node {r['node']})" if r["place"] == "scene"
             else "in the robot's hand" if r["place"] == "held" else "gone")
    print(f"  stage {r['stage_from']} until {until}: {where}, {r['room_label']}")

# Did it reach the goal?  Where the teacup is now, and where the instruction wants it.
now = store.sql("SELECT container_label, room_label FROM history(?, ?) WHERE stage_to IS NULL",
                (episode.id, first.id))
place = now[0][0] if now and now[0][0] else None
print(f"\nfinished: {episode.finished}; the {OBJECT} is now "
      f"{'on the ' + place if place else 'not on any furniture'}; "
      f"goal (on the {GOAL}) {'reached' if place == GOAL else 'not reached'}")
store.close()
scratch.cleanup()
