"""The randomized task family of WholeArmGraspRandom-v0.

Each task draws, independently and uniformly (angles in degrees):

=================  ====================================================================
initial pose       x in [-0.02, 0.02] m, z in [0.28, 0.32] m, phi in [10, 30] deg
goal pose          x in [-0.01, 0.01] m, phi in [-5, 5] deg, z = (lowest point of the
                   ellipse at that angle above the palm) + [0, 0.03] m
semi-axes          a in [0.17, 0.20] m, b in [0.13, 0.16] m
object mass        [2.5, 3.5] kg; inertia m (a^2 + b^2) / 4 (the paper's relation)
friction mu        [0.2, 0.4]
link radius        [5, 12] mm
=================  ====================================================================

everything else as in the paper's task. A draw is kept when :func:`wag_gym.grasp.initial_grasp`
finds an initial grasp for it (second links touching, statically holdable with margin) *and* the
all-rolling plan from that grasp reaches the goal (``Grasp.rolling_reach == t_goal``), so every
task of the family has at least one feasible plan; otherwise it is redrawn (at most
``max_tries`` times). Without the second condition about a quarter of the draws are unsolvable:
a first link touches the object while its finger rolls, and no mode sequence avoids it (the
baselines' exhaustive search found none). Tasks are a pure function of the seed.

The **wide family** (:func:`sample_wide_task`, :func:`seeded_wide_task`) asks
for more: goal rotations up to +-45 deg, goal shifts up to +-5 cm in x, goals near the palm
(clearance 0-1 cm) and friction 0.1-0.4, the other ranges as above (:data:`WIDE_RANGES`). It keeps
every draw that admits an initial grasp, and is **not** filtered by what a plan reaches: it is the
population of the reachable-set study (``experiments/reachable_set.py``). Its draws have one
``mu``; per-link friction (a padded distal link, a smooth proximal one:
``TaskParams.link_mu``) is measured on the study's draws by ``experiments/link_friction.py``.

The **dexterous tier** (:func:`dexterous_tier`, :func:`dexterous_task`) is a fixed list of wide
draws, each with the initial grasp it starts from, chosen by ``experiments/dexterous_tier.py``
from the reachable-set study: tasks that no rolling-only plan solves from any of the admissible
grasps tried and that a plan with further decisions (mode sequences, event decisions, the
null-space parameter, switching on the move) solves from the tier's grasp, plus at most a third
of rolling-solvable tasks for contrast. Its file ``data/dexterous_tier.json`` names the split of
every task: ``train`` (the pool the ``WholeArmGraspDexterous*`` ids draw from) or ``held_out``
(the benchmark's).
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wag_gym.grasp import Grasp, GraspCandidate, admissible_grasps, initial_grasp
from wag_gym.task import DEFAULT_TASK, TaskParams

__all__ = [
    "RANGES",
    "WIDE_RANGES",
    "WideDraw",
    "sample_task",
    "seeded_task",
    "sample_wide_task",
    "seeded_wide_task",
    "DEXTEROUS_TIER_FILE",
    "dexterous_tier",
    "dexterous_split",
    "dexterous_task",
]

RANGES = {
    "x_start": (-0.02, 0.02),
    "z_start": (0.28, 0.32),
    "phi_start_deg": (10.0, 30.0),
    "x_goal": (-0.01, 0.01),
    "phi_goal_deg": (-5.0, 5.0),
    "z_goal_clearance": (0.0, 0.03),
    "a": (0.17, 0.20),
    "b": (0.13, 0.16),
    "object_mass": (2.5, 3.5),
    "mu": (0.2, 0.4),
    "link_radius": (0.005, 0.012),
}


def _draw(rng: np.random.Generator, ranges: dict | None = None) -> TaskParams:
    u = {k: float(rng.uniform(*v)) for k, v in (RANGES if ranges is None else ranges).items()}
    a, b = u["a"], u["b"]
    phi_goal = math.radians(u["phi_goal_deg"])
    lowest = math.sqrt((a * math.sin(phi_goal)) ** 2 + (b * math.cos(phi_goal)) ** 2)
    m = u["object_mass"]
    return DEFAULT_TASK.replace(
        q_start=(u["x_start"], u["z_start"], math.radians(u["phi_start_deg"])),
        q_goal=(u["x_goal"], lowest + u["z_goal_clearance"], phi_goal),
        semi_axes=(a, b),
        object_mass=m,
        object_inertia=m * (a * a + b * b) / 4.0,
        mu=u["mu"],
        link_radius=u["link_radius"],
    )


def sample_task(rng: np.random.Generator, max_tries: int = 50) -> tuple[TaskParams, Grasp]:
    """Draw a task of the family and its initial grasp.

    Args:
        rng: The random generator (the environment's ``np_random``).
        max_tries: Redraws allowed when a draw admits no initial grasp.

    Returns:
        ``(task, grasp)``.

    Raises:
        RuntimeError: if no draw admitted a grasp (with the last reason).
    """
    reason = ""
    for _ in range(max_tries):
        task = _draw(rng)
        try:
            grasp = initial_grasp(task)
        except ValueError as exc:
            reason = str(exc)
            continue
        if grasp.rolling_reach >= task.t_goal:
            return task, grasp
        reason = f"the all-rolling plan stops at t={grasp.rolling_reach:.3f} s"
    raise RuntimeError(
        f"no task of the family admitted an initial grasp in {max_tries} draws: {reason}"
    )


@functools.lru_cache(maxsize=256)
def seeded_task(seed: int) -> tuple[TaskParams, Grasp]:
    """Task number ``seed`` of the family.

    The benchmark (``experiments/configs/benchmark.yaml``) uses 1000..1019, held out from the
    training pool ``0 .. task_pool - 1`` of the randomized variants.
    """
    return sample_task(np.random.default_rng([0x5A6, int(seed)]))


# ------------------------------------------------------------------------------ the wide family

#: The wide family: today's ranges, with goal rotations up to +-45 deg, goal
#: shifts up to +-5 cm in x, goals nearer the palm (clearance up to 1 cm: the ellipse ends close
#: to the palm, where a first link must touch it) and friction down to 0.1.
WIDE_RANGES = {
    **RANGES,
    "x_goal": (-0.05, 0.05),
    "phi_goal_deg": (-45.0, 45.0),
    "z_goal_clearance": (0.0, 0.01),
    "mu": (0.1, 0.4),
}


@dataclass(frozen=True)
class WideDraw:
    """A task of the wide family, its derived grasp and the draws discarded before it.

    Attributes:
        task: The task.
        grasp: Its derived initial grasp (:func:`wag_gym.grasp.initial_grasp`).
        discarded: Why each earlier draw of the same seed was discarded (no admissible grasp),
            in order.
    """

    task: TaskParams
    grasp: Grasp
    discarded: tuple[str, ...] = ()


def sample_wide_task(rng: np.random.Generator, max_tries: int = 50) -> WideDraw:
    """Draw a task of the wide family (:data:`WIDE_RANGES`, uniform and independent).

    Unlike :func:`sample_task`, a draw is **not** filtered by what any plan reaches: it is kept
    as soon as it admits an initial grasp (the task must start holdable:
    :func:`wag_gym.grasp.initial_grasp` finds second-link contacts that hold the object at rest
    with friction to spare), whether or not rolling, or anything else, then reaches the goal. A
    draw that admits no grasp is discarded with the reason, and redrawn.

    Args:
        rng: The random generator.
        max_tries: Draws allowed.

    Returns:
        The :class:`WideDraw`.

    Raises:
        RuntimeError: if no draw admitted a grasp (with the last reason).
    """
    discarded: list[str] = []
    for _ in range(max_tries):
        task = _draw(rng, WIDE_RANGES)
        try:
            grasp = initial_grasp(task)
        except ValueError as exc:
            discarded.append(str(exc))
            continue
        return WideDraw(task, grasp, tuple(discarded))
    raise RuntimeError(
        f"no task of the wide family admitted an initial grasp in {max_tries} draws: "
        f"{discarded[-1] if discarded else ''}"
    )


def seeded_wide_task(seed: int) -> WideDraw:
    """Task number ``seed`` of the wide family (a pure function of the seed)."""
    return sample_wide_task(np.random.default_rng([0x31DE, int(seed)]))


# ------------------------------------------------------------------------------ the dexterous tier

#: The tier's task list, written by ``python -m experiments.dexterous_tier``.
DEXTEROUS_TIER_FILE = Path(__file__).with_name("data") / "dexterous_tier.json"


@functools.lru_cache(maxsize=1)
def dexterous_tier() -> dict:
    """The tier file: ``{"header": {...}, "tasks": [entry, ...]}``; entry ``i`` is task ``i``.

    Each entry has ``wide_seed`` (the task is :func:`seeded_wide_task` of it), ``grasp`` (the
    index of its initial grasp in :func:`wag_gym.grasp.admissible_grasps`, -1 for the derived
    :func:`~wag_gym.grasp.initial_grasp`), ``theta`` (those joint angles, for checking), ``kind``
    (``dexterous`` or ``rolling``), ``solved_by`` (the least lever of the study that solves it),
    ``plan`` (that lever's plan, as text) and ``split`` (``train`` or ``held_out``); a dexterous
    entry also has the plan the tier's env found (``tier_plan``, its native actions
    ``tier_plan_actions`` as ``[mode index, fraction, null_motion]`` and ``tier_plan_cost``).

    Raises:
        FileNotFoundError: when the file is missing (an incomplete install).
    """
    return json.loads(DEXTEROUS_TIER_FILE.read_text())


def dexterous_split(split: str) -> tuple[int, ...]:
    """The task indices of ``split`` (``"train"`` or ``"held_out"``), in order.

    Raises:
        ValueError: for another split name.
    """
    if split not in ("train", "held_out"):
        raise ValueError(f"split must be 'train' or 'held_out', got {split!r}")
    return tuple(i for i, e in enumerate(dexterous_tier()["tasks"]) if e["split"] == split)


@functools.lru_cache(maxsize=256)
def dexterous_task(index: int) -> tuple[TaskParams, Grasp | GraspCandidate]:
    """Task ``index`` of the dexterous tier and the grasp it starts from.

    Raises:
        ValueError: for an index outside the tier.
    """
    tasks = dexterous_tier()["tasks"]
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)):
        raise ValueError(f"dexterous task index must be an integer, got {index!r}")
    if not 0 <= index < len(tasks):
        raise ValueError(f"dexterous task index must be in [0, {len(tasks)}), got {index}")
    entry = tasks[int(index)]
    draw = seeded_wide_task(entry["wide_seed"])
    grasp = draw.grasp if entry["grasp"] < 0 else admissible_grasps(draw.task)[entry["grasp"]]
    return draw.task, grasp
