"""Trajectory export: ``trajectory.csv`` of a plan, and of an executed episode.

One row per instant of the plan (:class:`~wag_gym.mechanics.inverse.PlanResult`), links numbered
1..4 like the joints. :func:`write_episode_csv` adds the executed object pose and the measured
contact states of an environment's episode (PyBullet; with ``physics="model"`` the executed
columns repeat the plan).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from wag_gym.mechanics.inverse import PlanResult, concatenate_results

__all__ = ["trajectory_columns", "trajectory_rows", "write_trajectory_csv", "write_episode_csv"]

_LINKS = (1, 2, 3, 4)


def trajectory_columns() -> list[str]:
    """Columns of ``trajectory.csv`` (links numbered 1..4 like the joints)."""
    cols = ["t", "segment", "x", "z", "phi", "x_dot", "z_dot", "phi_dot"]
    cols += [f"theta{i}" for i in _LINKS] + [f"theta{i}_dot" for i in _LINKS]
    cols += [f"tau{i}" for i in _LINKS] + ["mode"]
    cols += [f"fN{i}" for i in _LINKS] + [f"fT{i}" for i in _LINKS] + [f"vT{i}" for i in _LINKS]
    return cols


def trajectory_rows(result: PlanResult) -> list[list]:
    """The rows of ``trajectory.csv`` for a plan result."""
    rows = []
    for i in range(len(result.t)):
        rows.append(
            [
                float(result.t[i]),
                int(result.segment[i]),
                *result.q[i],
                *result.q_dot[i],
                *result.theta[i],
                *result.theta_dot[i],
                *result.tau[i],
                result.modes[i],
                *result.f_n[i],
                *result.f_t[i],
                *result.slip_velocity[i],
            ]
        )
    return rows


def write_trajectory_csv(
    result: PlanResult, path: str | Path, extra: dict[str, list] | None = None
) -> Path:
    """Write ``trajectory.csv``; ``extra`` adds columns (name -> per-instant values).

    Raises:
        ValueError: when the file cannot be written (naming the path and the reason).
    """
    path = Path(path)
    extra = extra or {}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(trajectory_columns() + list(extra))
            for i, row in enumerate(trajectory_rows(result)):
                w.writerow(
                    [f"{v:.10g}" if isinstance(v, float) else v for v in row]
                    + [extra[k][i] for k in extra]
                )
    except OSError as exc:
        raise ValueError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
    return path


def write_episode_csv(env, path: str | Path) -> Path:
    """Write an environment's episode so far: the plan and what was executed.

    Columns: those of :func:`trajectory_columns`, then the executed object pose ``x_exec, z_exec,
    phi_exec`` and the measured contact states ``touch1..4`` and ``slide1..4`` (PyBullet; the last
    sample held). With ``physics="model"`` the executed columns repeat the plan.

    Args:
        env: A :class:`~wag_gym.envs.WholeArmGraspEnv` (or a wrapper of one).
        path: The CSV file.

    Raises:
        ValueError: when no segment has been executed yet.
    """
    segments = env.unwrapped.segments
    if not segments:
        raise ValueError("no segment has been executed in this episode yet")
    plan = concatenate_results([s.plan for s in segments])
    names = ("x_exec", "z_exec", "phi_exec", *(f"touch{i}" for i in _LINKS))
    extra: dict[str, list] = {k: [] for k in (*names, *(f"slide{i}" for i in _LINKS))}
    for seg in segments:
        ex = seg.execution
        n = len(seg.plan.t)
        if ex is None:
            q = seg.plan.q
            touch = np.array([[c != "-" for c in m] for m in seg.plan.modes])
            slide = np.array([[c == "S" for c in m] for m in seg.plan.modes])
        else:
            rows = np.searchsorted(ex.t, seg.plan.t, side="right") - 1
            q = ex.q[np.clip(rows, 0, len(ex.t) - 1)]
            samples = np.searchsorted(ex.sample_index, np.arange(n), side="right") - 1
            samples = np.clip(samples, 0, max(len(ex.sample_index) - 1, 0))
            touch = ex.touching[samples] if len(ex.touching) else np.zeros((n, 4), bool)
            slide = ex.sliding[samples] if len(ex.sliding) else np.zeros((n, 4), bool)
        for name, col in zip(("x_exec", "z_exec", "phi_exec"), q.T):
            extra[name].extend(f"{v:.10g}" for v in col)
        for i in range(4):
            extra[f"touch{i + 1}"].extend(int(v) for v in touch[:, i])
            extra[f"slide{i + 1}"].extend(int(v) for v in slide[:, i])
    return write_trajectory_csv(plan, path, extra)
