"""Exhaustive search over the environment's own decisions: contact events, redundancy, motion.

:func:`decision_search` is the branch and bound of :func:`baselines.policies.exhaustive_search`
run on the environment itself (its model-physics :meth:`planning_copy`) instead of on the bare
inverse problem, so that it branches wherever the environment offers a decision:

* with ``event_rule="decide"`` a touch ends the segment, and the search tries **every** mode of
  the new contact set that :meth:`~wag_gym.envs.WholeArmGraspEnv.mode_refusal` admits (2SR, 3S,
  4S, and the "joins, the others keep theirs" mode among them), each continuing the stopped
  segment's polynomial;
* with ``redundancy=True`` it tries each level of ``null_levels`` for the modes with a
  one-dimensional null space of ``J_A`` (RS, 3S: ``2 n_R + n_S = 3``), and 0 for the others;
* with ``switch_on_move=True`` the object keeps moving through the interior switches and a
  refused S->R switch is pruned like any infeasible mode.

The node of the search is the environment's state (:meth:`~wag_gym.envs.WholeArmGraspEnv.snapshot`),
its children are the native actions (mode, switching time on the grid, null-space level), and a
child is expanded when its :meth:`step` succeeds. Because the env judges every segment, a plan
found here is, by construction, a plan the environment accepts; a policy replays its actions.
Every segment cost is >= 0, so a prefix whose cost reaches the best complete cost is dropped: the
result is the optimum over the decisions on the grid (``first_found=False``) unless the
evaluation budget stops the search (``complete=False``). Ties keep the first found; the order is
canonical mode index, then the switching time longest first, then the null levels as given.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from wag_gym.evaluation.policy import NativeAction, native_action
from wag_gym.modes import ContactMode, decode_mode

__all__ = ["DecisionPlan", "decision_search", "redundant"]


@dataclass
class DecisionPlan:
    """The result of :func:`decision_search`.

    Attributes:
        found: Whether some sequence of decisions reaches the goal.
        actions: The native actions of the best plan, in order (replay them on the env).
        modes: Their modes (canonical text).
        starts: The env's time at each decision [s] (after a touch: the touch time).
        null_motions: The null-space level of each decision (0 where not redundant).
        touches: Decisions that ended at a touch (``event_rule="decide"``).
        cost: Planned cost of the best plan (eq. 31; ``inf`` if none).
        n_evaluations: Segments solved (calls of ``env.step`` past the mode check).
        n_refused: Modes refused at a decision state by ``mode_refusal``.
        complete: False when the budget stopped the search before it was exhausted.
        wall_time: Wall time [s].
    """

    found: bool
    actions: list[NativeAction] = field(default_factory=list)
    modes: list[str] = field(default_factory=list)
    starts: list[float] = field(default_factory=list)
    null_motions: list[float] = field(default_factory=list)
    touches: int = 0
    cost: float = math.inf
    n_evaluations: int = 0
    n_refused: int = 0
    complete: bool = True
    wall_time: float = 0.0

    @property
    def switch_times(self) -> list[float]:
        """The interior decision times (``starts[1:]``) [s]."""
        return self.starts[1:]


def redundant(mode: ContactMode) -> bool:
    """Whether ``mode`` leaves a one-dimensional null space of ``J_A`` (``2 n_R + n_S = 3``:
    RS, 3S), where the ``null_motion`` parameter acts."""
    return 2 * mode.n_rolling + mode.n_sliding == 3


def _grid_times(env, grid: float) -> list[float]:
    """The next switching times on the grid, longest first (``t_goal`` first)."""
    T = env.task.t_goal
    n = int(round(T / grid))
    first = env.t + env.min_segment - 1e-9
    times = [T] + [round(k * grid, 12) for k in range(n - 1, 0, -1)]
    return [t for t in times if t >= first]


def decision_search(
    env,
    grid: float = 0.25,
    null_levels: Sequence[float] = (0.0,),
    max_evaluations: int | None = 200_000,
    first_found: bool = False,
    observer: Callable[[str, float, float, dict], None] | None = None,
) -> DecisionPlan:
    """The cheapest sequence of the environment's decisions on a time grid (branch and bound).

    Args:
        env: The native environment, reset (any physics: the search runs on its
            :meth:`~wag_gym.envs.WholeArmGraspEnv.planning_copy`, from its current state).
        grid: Switching times on ``k grid`` [s]; must divide ``t_goal``.
        null_levels: Levels of ``null_motion`` in [-1, 1] tried for redundant modes (used when
            ``env.redundancy``).
        max_evaluations: Budget of solved segments (None: unbounded).
        first_found: Stop at the first plan that reaches the goal (reachability).
        observer: Called as ``observer(mode, t_start, t_end, info)`` for every refused mode
            (``t_end`` = ``t_start``, ``info`` with ``failure``, ``failure_code``,
            ``failure_time`` and ``failure_link`` = -1) and every failed step (``info`` the
            step's info, with the same keys).

    Returns:
        The :class:`DecisionPlan`.

    Raises:
        ValueError: for a grid that does not divide ``t_goal``, a null level outside [-1, 1],
            or a budget < 1.
    """
    start = time.perf_counter()
    env = getattr(env, "unwrapped", env)
    T = env.task.t_goal
    if not (isinstance(grid, (int, float)) and math.isfinite(grid) and grid > 0):
        raise ValueError(f"grid must be a finite time > 0 [s], got {grid!r}")
    if abs(T / grid - round(T / grid)) > 1e-9:
        raise ValueError(f"grid={grid} must divide t_goal={T} into whole slots")
    levels = [float(v) for v in null_levels]
    if not levels or any(not (math.isfinite(v) and -1.0 <= v <= 1.0) for v in levels):
        raise ValueError(f"null_levels must be numbers in [-1, 1], got {list(null_levels)!r}")
    if max_evaluations is not None and (
        isinstance(max_evaluations, bool) or not isinstance(max_evaluations, int)
    ):
        raise ValueError(f"max_evaluations must be a positive integer, got {max_evaluations!r}")
    if max_evaluations is not None and max_evaluations < 1:
        raise ValueError(f"max_evaluations must be a positive integer, got {max_evaluations!r}")
    if not env.redundancy:
        levels = [0.0]
    twin = env.planning_copy()
    stats = {"evals": 0, "refused": 0}
    best: dict = {"cost": math.inf, "path": None}
    stopped = False

    def expand(path: list) -> None:
        nonlocal stopped
        state = twin.snapshot()
        t0 = twin.t
        times = [None] if twin.continuing else _grid_times(twin, grid)
        for index in np.flatnonzero(twin.action_masks()):
            mode = decode_mode(int(index), twin.contacts)
            why, code = twin.mode_refusal(mode)
            if why:
                stats["refused"] += 1
                if observer is not None:
                    info = {"failure": why, "failure_code": int(code), "failure_time": t0}
                    observer(str(mode), t0, t0, {**info, "failure_link": -1})
                continue
            for t_next in times:
                for level in levels if redundant(mode) else [0.0]:
                    if max_evaluations is not None and stats["evals"] >= max_evaluations:
                        stopped = True
                        return
                    stats["evals"] += 1
                    action = native_action(twin, mode, T if t_next is None else t_next, level)
                    _, _, terminated, _, info = twin.step(action)
                    if info["failure_code"]:
                        if observer is not None:
                            observer(str(mode), t0, twin.t if t_next is None else t_next, info)
                    elif twin.episode_cost < best["cost"]:
                        step = [*path, (action, str(mode), t0, level, twin.continuing)]
                        if terminated:
                            best["cost"], best["path"] = twin.episode_cost, step
                            if first_found:
                                stopped = True
                        else:
                            expand(step)
                    twin.restore(state)
                    if stopped:
                        return

    expand([])
    path = best["path"] or []
    return DecisionPlan(
        found=bool(path),
        actions=[p[0] for p in path],
        modes=[p[1] for p in path],
        starts=[p[2] for p in path],
        null_motions=[p[3] for p in path],
        touches=sum(p[4] for p in path),
        cost=best["cost"],
        n_evaluations=stats["evals"],
        n_refused=stats["refused"],
        complete=not stopped or (first_found and bool(path)),
        wall_time=time.perf_counter() - start,
    )
