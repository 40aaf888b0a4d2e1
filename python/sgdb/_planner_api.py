"""sgdb.Planner: the GRID planner (imported on first use of sgdb.Planner; loads LibTorch)."""

from __future__ import annotations

import os

from . import _core
from . import _planner
from ._core import Episode, Store
from ._planner import LoopResult, LoopStep, Prediction, StepResult  # noqa: F401

__all__ = ["Planner", "Prediction", "LoopResult", "LoopStep", "StepResult"]


def _episode(store_or_episode, episode, instruction):
    """(Episode, instruction) from plan()'s two call forms."""
    if isinstance(store_or_episode, Episode):
        if isinstance(episode, str) and instruction is None:
            return store_or_episode, episode  # plan(episode, "instruction")
        if episode is not None:
            raise TypeError("pass an Episode, or a Store and an episode id")
        return store_or_episode, instruction
    if not isinstance(store_or_episode, Store):
        raise TypeError("expected an Episode or a Store")
    if isinstance(episode, Episode):
        return episode, instruction
    return store_or_episode.episode(int(episode)), instruction


class Planner:
    """The GRID planner: instruction + robot graph + scene graph -> next subtask.

    Immutable after load(); may be used from several threads at once (every call
    releases the GIL).  The first Planner loaded also answers the SQL function
    plan_step(episode, stage, instruction) in every Store of the process.
    """

    def __init__(self, impl):
        self._impl = impl

    @classmethod
    def load(cls, path=None, *, encoder_path=None, threads=0, max_nodes=1000) -> "Planner":
        """Loads a checkpoint written by `sgdb train` (None: the shipped default
        model, planner/models/grid-default.pt) and its text encoder.

        encoder_path: the text-encoder file, overriding the checkpoint's (GloVe cache).
        threads: LibTorch intra-op threads (0: leave LibTorch's setting).
        max_nodes: larger scenes are read through their candidates (0: no cap).
        Raises NotFoundError (no such file) or ModelError.
        """
        impl = _planner.Planner._load(os.fspath(path) if path is not None else "",
                                      os.fspath(encoder_path) if encoder_path else "",
                                      int(threads), int(max_nodes))
        p = cls(impl)
        global _sql_planner
        if _sql_planner is None:
            _sql_planner = impl
            _core._set_plan_step_hook(
                lambda ep, stage, profile, instruction, world:
                    impl._sql_step(world, instruction, profile))
        return p

    @property
    def info(self) -> dict:
        """The model: path, variant, encoder_id, config, epochs, val_subtask_acc, max_words."""
        return self._impl.info

    def predict(self, world, instruction) -> Prediction:
        """One network step: a Prediction with .subtask and NumPy arrays
        .action_log_probs [8] (indexed like sgdb.ACTIONS), .object_ids [N],
        .object_log_probs [N]."""
        return self._impl.predict(world, instruction)

    def predict_batch(self, queries) -> list:
        """predict() for a list of (world, instruction) pairs, in one batch."""
        return self._impl.predict_batch(list(queries))

    def featurize(self, world, instruction) -> dict:
        """The network's input as NumPy arrays (for training your own models):
        words [L, D], instruction [D], robot [4, T], scene [N, T], scene_adj [N, N]
        (bool), node_ids [N]."""
        return self._impl.featurize(world, instruction)

    def plan(self, store_or_episode, episode=None, instruction=None, *, on_step=None,
             greedy=False, **options) -> LoopResult:
        """Plans the episode from its newest stage and executes the plan with
        the updater, recording each stage, until finish.

            planner.plan(episode)                       # the episode's own instruction
            planner.plan(episode, "Put the mug in the sink")
            planner.plan(store, 3, "Put the mug in the sink")
            planner.plan(episode, greedy=True)          # the greedy loop

        By default (as `sgdb plan`) by search over snapshots: toward the
        episode's goal, else toward the goal read from the words (stored with
        the episode; see goal_of in SQL).  `finished` then means the goal holds
        (result.goal_met, result.goal_unmet).  Search options: max_steps=40,
        beam=8, expand=6, top_objects=16, max_depth=40, max_expansions=4000,
        dedup, unmet_cost=30, coverage_cost=40, goal_reader (a path, or
        "none").  greedy=True: the greedy loop, one network step at a time with
        the loop rules; its options: max_steps=40, mask_infeasible,
        top_objects=16, detect_loops, avoid_undo, place_in_room, avoid_noop,
        avoid_revisit, split_long.  on_step(LoopStep) is called after each step.
        """
        ep, text = _episode(store_or_episode, episode, instruction)
        if greedy:
            return self._impl._plan(ep, text, on_step, options)
        if "goal_reader" in options and options["goal_reader"] is not None:
            options["goal_reader"] = os.fspath(options["goal_reader"])
        return self._impl._plan_search(ep, text, on_step, options)

    def plan_step(self, store_or_episode, episode=None, instruction=None, *, apply=False,
                  **loop_options) -> StepResult:
        """The next subtask for the episode's newest stage, with the loop's safe
        decoding, for a robot that executes steps itself: execute
        result.subtask, then record it with episode.apply(result.subtask) (or
        pass apply=True), or write what the robot saw with episode.observe(world).
        result.confidence is the network's probability of that subtask."""
        ep, text = _episode(store_or_episode, episode, instruction)
        return self._impl._plan_step(ep, text, bool(apply), loop_options)

    def __repr__(self):
        i = self.info
        return f"Planner({i['path']!r}, variant={i['variant']!r})"


_sql_planner = None
