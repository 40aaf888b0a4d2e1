"""Train your own planner head in PyTorch on sgdb's features of the GRID data.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/train_torch.py \
        [--grid DIR] [--samples 400] [--epochs 2] [--batch 16]

sgdb.datasets.featurized(GridDataset(DIR), planner) gives, per sample (one
stage of a task), the planner's own network input as NumPy arrays and the
ground truth: the action's index in sgdb.ACTIONS and the target object's row
in the scene features (-1 for finish).  This script pads them into batches
and trains a tiny model on them:

    instruction  = mean of the word vectors (projected)
    object score = MLP([node, instruction, node * instruction, robot])  per node
    action       = MLP([instruction, robot, mean of the nodes])

With PyTorch missing (Debian: python3-torch) it says so and still shows the
same batches as NumPy arrays, so you can see what a model would get.
"""

import argparse
import os
import pathlib
import random
import sys
import time

import numpy as np

import sgdb
from sgdb import datasets

REPO = pathlib.Path(__file__).resolve().parents[2]

# ---- command line ----------------------------------------------------------------------
ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
ap.add_argument("--grid", default=os.environ.get(
    "SGDB_GRID_MINI", REPO.parent / "shared" / "datasets" / "grid-mini"),
    help="a GRID-layout dataset (default: $SGDB_GRID_MINI or ../shared/datasets/grid-mini)")
ap.add_argument("--samples", type=int, default=400, help="how many samples to use (default 400)")
ap.add_argument("--epochs", type=int, default=2)
ap.add_argument("--batch", type=int, default=16)
ap.add_argument("--seed", type=int, default=0)
args = ap.parse_args()

grid = pathlib.Path(args.grid)
if not grid.is_dir():
    sys.exit(f"no GRID dataset at {grid}: pass --grid, or set SGDB_GRID_MINI")

# ---- the features come from the planner (its text encoder and node encoding) -------------
if not sgdb.planner_available():
    print("this build has no planner (sgdb._planner, LibTorch): featurized() needs it; nothing to do")
    sys.exit(0)
try:
    planner = sgdb.Planner.load()
except sgdb.Error as e:
    print(f"the planner did not load ({type(e).__name__}: {e}); nothing to do")
    sys.exit(0)

# ---- the samples: a random subset of the tasks, split train / validation by task ---------
# GridDataset reads lazily; a Sample is one stage of a task with its
# ground-truth subtask.  Splitting by task keeps the stages of one task together.
rng = random.Random(args.seed)
by_task: dict[tuple[int, int], list[datasets.Sample]] = {}
for s in datasets.GridDataset(grid):
    by_task.setdefault((s.scene, s.task), []).append(s)
tasks = sorted(by_task)
rng.shuffle(tasks)
chosen, n = [], 0
for t in tasks:
    if n >= args.samples:
        break
    chosen.append(t)
    n += len(by_task[t])
cut = max(1, len(chosen) // 5)
val_tasks, train_tasks = chosen[:cut], chosen[cut:]


def featurize(task_keys):
    """[(features dict, action index, object row)] for the stages of these tasks."""
    samples = [s for t in task_keys for s in by_task[t]]
    return list(datasets.featurized(samples, planner))


t0 = time.perf_counter()
train, val = featurize(train_tasks), featurize(val_tasks)
print(f"featurized {len(train)} training and {len(val)} validation samples "
      f"({len(train_tasks)} + {len(val_tasks)} tasks) in {time.perf_counter() - t0:.1f} s")
x0 = train[0][0]
print("one sample:", {k: (v.shape, str(v.dtype)) for k, v in x0.items()})
D = x0["words"].shape[1]   # word-vector size
T = x0["scene"].shape[1]   # node-feature size
A = len(sgdb.ACTIONS)


# ---- batches: pad the words and the nodes, with masks -------------------------------------
def batches(data, batch_size, shuffle):
    """NumPy batches: words [B, L, D] + word_mask, scene [B, N, T] + node_mask,
    robot [B, 4, T], action [B], object_row [B] (-1: no object, finish)."""
    order = list(range(len(data)))
    if shuffle:
        rng.shuffle(order)
    for i in range(0, len(order), batch_size):
        part = [data[j] for j in order[i:i + batch_size]]
        L = max(x["words"].shape[0] for x, _, _ in part)
        N = max(x["scene"].shape[0] for x, _, _ in part)
        b = {
            "words": np.zeros((len(part), L, D), np.float32),
            "word_mask": np.zeros((len(part), L), bool),
            "scene": np.zeros((len(part), N, T), np.float32),
            "node_mask": np.zeros((len(part), N), bool),
            "robot": np.stack([x["robot"] for x, _, _ in part]).astype(np.float32),
            "action": np.array([a for _, a, _ in part], np.int64),
            "object_row": np.array([r for _, _, r in part], np.int64),
        }
        for k, (x, _, _) in enumerate(part):
            words, scene = x["words"], x["scene"]
            b["words"][k, :len(words)] = words
            b["word_mask"][k, :len(words)] = True
            b["scene"][k, :len(scene)] = scene
            b["node_mask"][k, :len(scene)] = True
        yield b


# ---- without PyTorch: show the batches and stop ------------------------------------------
try:
    import torch
    from torch import nn
except ImportError:
    print("\nPyTorch is not installed (Debian: apt-get install python3-torch); "
          "here are the batches a model would be trained on:")
    for i, b in enumerate(batches(train, args.batch, shuffle=False)):
        if i == 2:
            break
        print(f"batch {i}:")
        for k, v in b.items():
            print(f"  {k:10s} {str(v.dtype):8s} {v.shape}")
        print(f"  actions: {[sgdb.ACTIONS[a] for a in b['action']]}")
    counts = np.bincount([a for _, a, _ in train], minlength=A)
    print("training actions:", dict(zip(sgdb.ACTIONS, counts.tolist())),
          f"(always guessing '{sgdb.ACTIONS[counts.argmax()]}' is right "
          f"{counts.max() / counts.sum():.0%} of the time)")
    sys.exit(0)


# ---- the model ---------------------------------------------------------------------------
class TinyPlanner(nn.Module):
    def __init__(self, d, t, hidden=64):
        super().__init__()
        self.instr = nn.Linear(d, hidden)        # the instruction, projected
        self.node_in = nn.Linear(t, hidden)      # each node, projected
        self.robot_in = nn.Linear(4 * t, hidden)  # the robot's four slots
        # Per node: its projection, the instruction's, their product (does this
        # node look like what the instruction names?) and the robot's.
        self.node = nn.Sequential(nn.Linear(4 * hidden, hidden), nn.ReLU(), nn.Linear(hidden, 1))
        self.action = nn.Sequential(nn.Linear(3 * hidden, hidden), nn.ReLU(), nn.Linear(hidden, A))

    def forward(self, words, word_mask, scene, node_mask, robot):
        # instruction: the mean of its word vectors (padding left out)
        m = word_mask.unsqueeze(-1).float()
        instr = self.instr((words * m).sum(1) / m.sum(1).clamp(min=1))      # [B, H]
        rob = self.robot_in(robot.flatten(1))                                # [B, H]
        nodes = self.node_in(scene)                                          # [B, N, H]
        B, N, H = nodes.shape
        i, r = instr.unsqueeze(1).expand(B, N, H), rob.unsqueeze(1).expand(B, N, H)
        object_logits = self.node(torch.cat([nodes, i, nodes * i, r], 2)).squeeze(-1)  # [B, N]
        object_logits = object_logits.masked_fill(~node_mask, float("-inf"))
        n = node_mask.unsqueeze(-1).float()
        pooled = (nodes * n).sum(1) / n.sum(1).clamp(min=1)                  # [B, H]
        action_logits = self.action(torch.cat([instr, rob, pooled], 1))     # [B, A]
        return action_logits, object_logits


def to_torch(b):
    return {k: torch.from_numpy(v) for k, v in b.items()}


def losses(model, b):
    """(action loss, object loss over the samples that have an object, the logits)."""
    action_logits, object_logits = model(b["words"], b["word_mask"], b["scene"], b["node_mask"],
                                         b["robot"])
    action_loss = nn.functional.cross_entropy(action_logits, b["action"])
    has_obj = b["object_row"] >= 0
    object_loss = (nn.functional.cross_entropy(object_logits[has_obj], b["object_row"][has_obj])
                   if has_obj.any() else action_loss.new_zeros(()))
    return action_loss, object_loss, action_logits, object_logits


@torch.no_grad()
def evaluate(model, data):
    """Mean loss and accuracies (action; object where there is one; both) on `data`."""
    model.eval()
    total, n, right_a, right_o, n_o, right_both = 0.0, 0, 0, 0, 0, 0
    for b in batches(data, 64, shuffle=False):
        b = to_torch(b)
        la, lo, al, ol = losses(model, b)
        total += (la + lo).item() * len(b["action"])
        n += len(b["action"])
        a_ok = al.argmax(1) == b["action"]
        has_obj = b["object_row"] >= 0
        o_ok = (ol.argmax(1) == b["object_row"]) | ~has_obj
        right_a += a_ok.sum().item()
        right_o += (o_ok & has_obj).sum().item()
        n_o += has_obj.sum().item()
        right_both += (a_ok & o_ok).sum().item()
    model.train()
    return total / n, right_a / n, right_o / max(1, n_o), right_both / n


torch.manual_seed(args.seed)
model = TinyPlanner(D, T)
opt = torch.optim.Adam(model.parameters(), lr=3e-3)
print(f"\nTinyPlanner: {sum(p.numel() for p in model.parameters())} parameters "
      f"(D={D}, T={T}); torch {torch.__version__}")
loss, acc_a, acc_o, acc = evaluate(model, val)
print(f"before training: val loss {loss:.3f}, action acc {acc_a:.0%}, object acc {acc_o:.0%}, "
      f"subtask acc {acc:.0%}")

# ---- the training loop -------------------------------------------------------------------
step = 0
for epoch in range(1, args.epochs + 1):
    running, seen = 0.0, 0
    for b in batches(train, args.batch, shuffle=True):
        b = to_torch(b)
        la, lo, _, _ = losses(model, b)
        opt.zero_grad()
        (la + lo).backward()
        opt.step()
        running += (la + lo).item()
        seen += 1
        step += 1
        if step % 10 == 0:
            print(f"  epoch {epoch} step {step:4d}: train loss {running / seen:.3f}")
            running, seen = 0.0, 0
    loss, acc_a, acc_o, acc = evaluate(model, val)
    print(f"epoch {epoch}: val loss {loss:.3f}, action acc {acc_a:.0%}, object acc {acc_o:.0%}, "
          f"subtask acc {acc:.0%}")

# For scale, the shipped planner on the same validation stages.  Not a fair
# race: it trained for many epochs on this scene's tasks (most of these
# stages included); train longer (--epochs 6) to see the tiny model climb.
samples = [s for t in val_tasks for s in by_task[t]]
right = sum(planner.predict(s.world, s.instruction).subtask == s.target for s in samples)
print(f"the shipped planner ({planner.info['variant']}, {planner.info['epochs']} epochs) on the "
      f"same validation stages: subtask acc {right / len(samples):.0%}")
