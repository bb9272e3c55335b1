"""One evaluation harness for every baseline and every trained agent.

:func:`evaluate` runs a policy (any object with ``reset(env)`` and ``act(obs, env)``, see
:class:`wag_gym.evaluation.policy.Policy`) for one episode per task on the native
WholeArmGrasp environment and returns one :class:`EpisodeRecord` per episode; :func:`summarize`
reduces records to the table's numbers; :func:`write_records_csv` and :func:`write_summary_json`
store them. Trained Stable-Baselines3 agents enter as :class:`wag_gym.evaluation.sb3.SB3Policy`.

Policies act on the unwrapped environment with native actions; an encoded id (Box, Discrete)
only chooses the task family and env arguments, so any agent evaluates on any id.

What is measured (per episode):

* ``cost``: the sum of ``info["cost"]`` over the steps, i.e. the **executed raw torque cost**
  ``int tau^T tau dt`` (eq. 31) of the torques actually applied (PyBullet: feedforward + PD;
  ``physics="model"``: the planned ones), *without* the failure penalty;
* ``planned_cost``: the sum of ``info["planned_cost"]``: the model cost of the executed segments;
* ``success`` (``info["is_success"]`` of the last step), ``failure`` (its ``info["failure"]``);
* ``modes`` (requested per segment, canonical), ``end_modes`` (``info["mode"]``: after contact
  events), ``switch_times`` (the ends of the executed segments before ``t_goal``);
* ``decision_time``: wall time spent in ``policy.reset`` (planning at reset) plus every
  ``policy.act``: the policy's computing time per task, the environment's own stepping excluded;
  ``episode_time`` is the whole episode including the environment;
* ``n_evaluations`` and ``policy_planned_cost``: the policy's ``n_evaluations`` and
  ``planned_cost`` attributes when it has them (None otherwise);
* ``goal_error_mm`` / ``goal_error_deg``: the distance of the measured final object pose from
  the goal pose (position [mm], angle [deg]), whether or not the episode succeeded;
* ``max_start_gap`` / ``max_start_slip``: the largest ``info["start_gap"]`` [m] and
  ``info["start_slip"]`` [m/s] over the states a decision started from (the steps that did not
  end the episode: the residuals the closed loop's measured states leave to the constraint
  stabilisation);
* ``env_seed``: the ``reset(seed=...)`` of the episode (``env_seeds`` of :func:`evaluate`: the
  mismatch draw of a ``mismatch`` env), None when the env was not seeded.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

from wag_gym.modes import decode_mode

__all__ = [
    "EpisodeRecord",
    "RECORD_FIELDS",
    "evaluate",
    "summarize",
    "write_records_csv",
    "write_summary_json",
    "task_label",
    "task_env_seed",
]


@dataclass
class EpisodeRecord:
    """The outcome of one episode (see the module docstring for how each field is measured).

    Attributes:
        policy: The policy's ``name``.
        task: ``"default"`` or ``"seed:N"`` (task ``N`` of the randomized family).
        task_seed: ``N``, or None for the default task.
        physics: ``"pybullet"`` or ``"model"``.
        success: Whether the object reached the goal pose at ``t_goal``.
        failure: The failure description ("" on success).
        cost: Executed raw torque cost, sum of ``info["cost"]`` (no penalty) [N^2 m^2 s].
        planned_cost: Model cost of the executed segments, sum of ``info["planned_cost"]``.
        episode_cost: The environment's ``episode_cost`` (cost plus failure penalties).
        modes: Requested mode per segment (canonical strings).
        end_modes: Mode at each segment's end (contact events included).
        switch_times: Ends of the executed segments, ``t_goal`` excluded [s].
        n_segments: Decisions taken.
        decision_time: Wall time of ``policy.reset`` + all ``policy.act`` calls [s].
        episode_time: Wall time of the whole episode, environment reset and steps included [s].
        n_evaluations: The policy's inverse-problem evaluations, if it reports them.
        policy_planned_cost: The model cost the policy expected, if it reports it.
        policy_seed: The policy's ``seed`` attribute, if any.
        final_t: The environment's time at the end of the episode [s].
        env_seed: The episode's ``reset(seed=...)``, None when not seeded.
        goal_error_mm: Distance of the final measured object position from the goal [mm].
        goal_error_deg: Its angle error [deg] (absolute).
        max_start_gap: Largest ``info["start_gap"]`` over the steps that did not end the
            episode [m].
        max_start_slip: Largest ``info["start_slip"]`` over those steps [m/s].
    """

    policy: str
    task: str
    task_seed: int | None
    physics: str
    success: bool
    failure: str
    cost: float
    planned_cost: float
    episode_cost: float
    modes: list[str]
    end_modes: list[str]
    switch_times: list[float]
    n_segments: int
    decision_time: float
    episode_time: float
    n_evaluations: int | None = None
    policy_planned_cost: float | None = None
    policy_seed: int | None = None
    final_t: float = 0.0
    env_seed: int | None = None
    goal_error_mm: float = 0.0
    goal_error_deg: float = 0.0
    max_start_gap: float = 0.0
    max_start_slip: float = 0.0

    def as_dict(self) -> dict:
        """A JSON-serialisable dict of the fields."""
        return dataclasses.asdict(self)


#: Columns of the per-episode CSV, in order (the :class:`EpisodeRecord` fields).
RECORD_FIELDS = tuple(f.name for f in dataclasses.fields(EpisodeRecord))


def task_label(task_seed: int | None) -> str:
    """``"default"`` for None, else ``"seed:N"``."""
    return "default" if task_seed is None else f"seed:{task_seed}"


def _check_seeds(task_seeds) -> list[int | None]:
    if task_seeds is None:
        return [None]
    if isinstance(task_seeds, (str, bytes)) or not isinstance(task_seeds, Iterable):
        raise ValueError(f"task_seeds must be None or a sequence of integers, got {task_seeds!r}")
    out: list[int | None] = []
    for s in task_seeds:
        if s is None:
            out.append(None)
        elif isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0:
            raise ValueError(f"task seeds must be integers >= 0 (or None: default), got {s!r}")
        else:
            out.append(int(s))
    if not out:
        raise ValueError("task_seeds is empty: give None (the default task) or some seeds")
    return out


def _make_env(env, physics: str, env_kwargs: dict | None) -> tuple[gym.Env, bool]:
    if isinstance(env, str):
        if physics not in ("pybullet", "model"):
            raise ValueError(f"physics must be 'pybullet' or 'model', got {physics!r}")
        if env not in gym.registry:
            raise ValueError(f"unknown environment id {env!r}")
        return gym.make(env, physics=physics, **(env_kwargs or {})), True
    if isinstance(env, gym.Env):
        if env_kwargs:
            raise ValueError("env_kwargs only apply when env is an id, not an environment")
        return env, False
    raise ValueError(f"env must be an environment id or a gymnasium.Env, got {env!r}")


def evaluate(
    policy,
    env: str | gym.Env = "WholeArmGrasp-v0",
    task_seeds: Sequence[int | None] | None = None,
    physics: str = "pybullet",
    env_kwargs: dict | None = None,
    on_episode: Callable[[gym.Env, EpisodeRecord], None] | None = None,
    env_seeds: Sequence[int] | None = None,
    env_seed_stride: int | None = None,
) -> list[EpisodeRecord]:
    """Run ``policy`` for one episode per task (and env seed) and record each episode.

    Args:
        policy: Any object with ``reset(env)`` and ``act(obs, env) -> action`` (``env`` is the
            unwrapped environment; the action is one of the environment's action space) and a
            ``name``; optional ``n_evaluations``, ``planned_cost``, ``seed`` attributes are
            recorded.
        env: An environment id (made with ``physics`` and ``env_kwargs``, closed at the end) or
            an environment instance (used as is; its own physics is recorded).
        task_seeds: None for one episode on the default task; else task seeds ``N`` (task ``N``
            of the randomized family, ``reset(options={"task_seed": N})``), None entries meaning
            the default task.
        physics: ``"pybullet"`` (default) or ``"model"``, for an environment id.
        env_kwargs: Further keyword arguments of ``gym.make`` for an id.
        on_episode: Called as ``on_episode(env, record)`` after each episode, before the next
            reset (e.g. to export the trajectory or draw figures).
        env_seeds: None for one unseeded episode per task (``reset(seed=None)``); else one
            episode per task and seed, ``reset(seed=s)`` (e.g. the mismatch draws of a
            ``mismatch`` env), the seeds inner.
        env_seed_stride: None: the same ``env_seeds`` on every task; else task ``N`` resets
            with ``s + env_seed_stride * (N + 1)`` (the default task with ``s``), so that every
            task gets its own draws, the same in any subset of tasks.

    Returns:
        One :class:`EpisodeRecord` per task (and env seed), in order.

    Raises:
        ValueError: for a bad id, physics, task seed or env seed.
        RuntimeError: if an episode does not terminate within ``max_decisions`` steps.
    """
    seeds = _check_seeds(task_seeds)
    resets = [None] if env_seeds is None else _check_env_seeds(env_seeds)
    if env_seed_stride is not None and (
        env_seeds is None
        or isinstance(env_seed_stride, bool)
        or not isinstance(env_seed_stride, (int, np.integer))
        or env_seed_stride < 1
    ):
        raise ValueError(
            f"env_seed_stride must be an integer >= 1 with env_seeds, got {env_seed_stride!r}"
        )
    env, owned = _make_env(env, physics, env_kwargs)
    records = []
    try:
        for seed in seeds:
            for env_seed in resets:
                if env_seed is not None:
                    env_seed = task_env_seed(env_seed, seed, env_seed_stride)
                records.append(_episode(policy, env, seed, env_seed))
                if on_episode is not None:
                    on_episode(env, records[-1])
    finally:
        if owned:
            env.close()
    return records


def task_env_seed(env_seed: int, task_seed: int | None, stride: int | None) -> int:
    """The reset seed of ``env_seed`` on task ``task_seed``: ``env_seed + stride (N + 1)`` for
    task ``N`` with a ``stride``, else ``env_seed`` (the default task: always ``env_seed``)."""
    if stride is None or task_seed is None:
        return int(env_seed)
    return int(env_seed) + int(stride) * (int(task_seed) + 1)


def _check_env_seeds(env_seeds) -> list[int]:
    if isinstance(env_seeds, (str, bytes)) or not isinstance(env_seeds, Iterable):
        raise ValueError(f"env_seeds must be None or a sequence of integers, got {env_seeds!r}")
    out = list(env_seeds)
    if not out or any(
        isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0 for s in out
    ):
        raise ValueError(f"env_seeds must be a non-empty sequence of integers >= 0, got {out!r}")
    return [int(s) for s in out]


def _episode(policy, env: gym.Env, seed: int | None, env_seed: int | None = None) -> EpisodeRecord:
    base = env.unwrapped
    start = time.perf_counter()
    options = {"task_family": "default"} if seed is None else {"task_seed": seed}
    obs, info = base.reset(seed=env_seed, options=options)
    t0 = time.perf_counter()
    policy.reset(base)
    decision = time.perf_counter() - t0
    modes, end_modes, ends = [], [], []
    cost = planned = gap = slip = 0.0
    done = False
    while not done:
        if len(modes) > base.max_decisions:
            raise RuntimeError(
                f"episode did not terminate within max_decisions={base.max_decisions} steps"
            )
        t0 = time.perf_counter()
        action = policy.act(obs, base)
        decision += time.perf_counter() - t0
        index, _ = base.decode(action)
        modes.append(str(decode_mode(index, base.contacts)))
        obs, _, terminated, truncated, info = base.step(action)
        done = terminated or truncated
        if not done:  # a state the next decision starts from
            gap = max(gap, float(info.get("start_gap", 0.0)))
            slip = max(slip, float(info.get("start_slip", 0.0)))
        cost += float(info["cost"])
        planned += float(info["planned_cost"])
        end_modes.append(str(info["mode"]))
        ends.append(float(info["switch_time"]))
    T = base.task.t_goal
    err = np.asarray(base.task.q_goal, dtype=float) - np.asarray(base.q_measured, dtype=float)
    return EpisodeRecord(
        policy=str(getattr(policy, "name", type(policy).__name__)),
        task=task_label(seed),
        task_seed=seed,
        physics=str(base.physics),
        success=bool(info["is_success"]),
        failure=str(info["failure"]),
        cost=cost,
        planned_cost=planned,
        episode_cost=float(info["episode_cost"]),
        modes=modes,
        end_modes=end_modes,
        switch_times=[t for t in ends if t < T],
        n_segments=len(modes),
        decision_time=decision,
        episode_time=time.perf_counter() - start,
        n_evaluations=_optional(getattr(policy, "n_evaluations", None), int),
        policy_planned_cost=_optional(getattr(policy, "planned_cost", None), float),
        policy_seed=_optional(getattr(policy, "seed", None), int),
        final_t=float(base.t),
        env_seed=env_seed,
        goal_error_mm=1e3 * float(np.hypot(err[0], err[1])),
        goal_error_deg=math.degrees(abs(float(err[2]))),
        max_start_gap=gap,
        max_start_slip=slip,
    )


def _optional(value, kind):
    return None if value is None else kind(value)


def _stats(values: list[float]) -> tuple[float | None, float | None]:
    if not values:
        return None, None
    arr = np.asarray(values, dtype=float)
    return float(arr.mean()), float(arr.std(ddof=1)) if len(arr) > 1 else 0.0


def summarize(records: Sequence[EpisodeRecord]) -> dict:
    """The table's numbers for a set of records (usually one policy on one task set).

    Args:
        records: The episodes.

    Returns:
        ``n_episodes``, ``n_success``, ``success_rate``; ``cost_mean``, ``cost_std`` (sample
        std, 0 for one episode), ``cost_min``, ``cost_max`` of the executed cost over the
        successful episodes (None without any); ``planned_cost_mean`` likewise;
        ``wall_time_mean`` / ``wall_time_std`` of the decision time per task (all episodes);
        ``episode_time_mean``; ``evaluations_mean`` (None when no record reports them);
        ``goal_error_mm_mean`` / ``goal_error_deg_mean`` over the successful episodes (None
        without any); ``start_gap_max`` / ``start_slip_max`` over all episodes; ``policies``
        and ``physics`` (the distinct values).

    Raises:
        ValueError: for no records.
    """
    if not records:
        raise ValueError("summarize needs at least one record")
    ok = [r for r in records if r.success]
    cost_mean, cost_std = _stats([r.cost for r in ok])
    planned_mean, _ = _stats([r.planned_cost for r in ok])
    wall_mean, wall_std = _stats([r.decision_time for r in records])
    episode_mean, _ = _stats([r.episode_time for r in records])
    evals = [r.n_evaluations for r in records if r.n_evaluations is not None]
    goal_mm, _ = _stats([r.goal_error_mm for r in ok])
    goal_deg, _ = _stats([r.goal_error_deg for r in ok])
    return {
        "policies": sorted({r.policy for r in records}),
        "physics": sorted({r.physics for r in records}),
        "n_episodes": len(records),
        "n_success": len(ok),
        "success_rate": len(ok) / len(records),
        "cost_mean": cost_mean,
        "cost_std": cost_std,
        "cost_min": min((r.cost for r in ok), default=None),
        "cost_max": max((r.cost for r in ok), default=None),
        "planned_cost_mean": planned_mean,
        "wall_time_mean": wall_mean,
        "wall_time_std": wall_std,
        "episode_time_mean": episode_mean,
        "evaluations_mean": float(np.mean(evals)) if evals else None,
        "goal_error_mm_mean": goal_mm,
        "goal_error_deg_mean": goal_deg,
        "start_gap_max": max(r.max_start_gap for r in records),
        "start_slip_max": max(r.max_start_slip for r in records),
    }


def _cell(value) -> str:
    if isinstance(value, list):
        return " ".join(_cell(v) for v in value)
    if isinstance(value, float):
        return f"{value:.10g}"
    return "" if value is None else str(value)


def write_records_csv(records: Sequence[EpisodeRecord], path: str | Path) -> Path:
    """Write one CSV row per episode (columns :data:`RECORD_FIELDS`; lists space-separated).

    Args:
        records: The episodes.
        path: Output file (parent directories are created).

    Returns:
        The path written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(RECORD_FIELDS)
        for r in records:
            w.writerow([_cell(getattr(r, f)) for f in RECORD_FIELDS])
    return path


def _jsonable(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return _jsonable(value.item())
    return value


def write_summary_json(summary: dict, path: str | Path) -> Path:
    """Write a summary (or any dict of them) as JSON; non-finite numbers become null.

    Args:
        summary: The dict.
        path: Output file (parent directories are created).

    Returns:
        The path written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_jsonable(summary), indent=2) + "\n")
    return path
