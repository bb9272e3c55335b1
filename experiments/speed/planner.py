"""Speed of the randomized planner on the default task, pinned to one core.

Run ``python -m experiments.speed.planner [--it-max 2 10] [--seeds 5] [--precheck] [--json FILE]``.
For each ``it_max`` and seed ``0..seeds-1`` it runs :class:`~baselines.planner.RandomizedPlanner`
on :data:`wag_gym.DEFAULT_TASK` and prints the wall time of the search (the re-evaluation of the
chosen plan by :func:`wag_gym.evaluate_plan` is reported separately), the inverse-problem
evaluations (calls of :func:`wag_gym.solve_segment`), the graph size and the cost found (eq. 31),
then the medians. The process is pinned to one core with ``os.sched_setaffinity``; the initial
grasp and the compiled kernels are loaded before timing. Target: ``it_max = 10`` in at most 2 s.

Measured (one core, seeds 0-4, defaults): ``it_max = 2``: median 0.08 s, 33 evaluations, cost
100.7 (best 99.5); ``it_max = 10``: median 0.36 s (max 0.43 s), 114 evaluations, cost 100.0
(best 99.5). The single all-rolling segment costs 105.8.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys

import numpy as np

from baselines.planner import RandomizedPlanner
from wag_gym.grasp import initial_grasp
from wag_gym.mechanics.feasibility import check_feasibility
from wag_gym.mechanics.inverse import solve_segment
from wag_gym.task import DEFAULT_TASK

__all__ = ["pin_to_one_core", "run", "main"]

TARGET_SECONDS = 2.0


def pin_to_one_core() -> int | None:
    """Pin this process to one core it may run on (the first allowed); return it (None: n/a)."""
    if not hasattr(os, "sched_setaffinity"):
        return None
    core = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {core})
    return core


def _warm_up(theta: np.ndarray) -> None:
    """Load the compiled kernels (numba cache) so that the first timed run does not pay it."""
    solve_segment(DEFAULT_TASK, "-R-R", 0.0, 0.05, theta)
    solve_segment(DEFAULT_TASK, "-S-R", 0.0, 0.05, theta)
    check_feasibility(DEFAULT_TASK, DEFAULT_TASK.q_start, theta, "-S-R")


def run(it_max_values=(2, 10), seeds: int = 5, **planner_kwargs) -> dict:
    """Run the planner for every ``it_max`` and seed on the default task.

    Args:
        it_max_values: The ``it_max`` values.
        seeds: Number of seeds (``0 .. seeds-1``).
        **planner_kwargs: Passed on to :class:`RandomizedPlanner`.

    Returns:
        ``{"runs": [plan_summary + it_max], "medians": {it_max: {...}}}``.
    """
    theta = initial_grasp(DEFAULT_TASK).theta
    _warm_up(theta)
    runs = []
    medians = {}
    for it_max in it_max_values:
        rows = []
        for seed in range(seeds):
            res = RandomizedPlanner(
                DEFAULT_TASK, it_max=it_max, seed=seed, theta0=theta, **planner_kwargs
            ).plan()
            row = res.plan_summary()
            rows.append(row)
            print(
                f"it_max={it_max:3d} seed={seed} wall={row['wall_time']:6.3f}s "
                f"evals={row['n_evaluations']:4d} nodes={row['n_nodes']:4d} "
                f"goals={row['n_goal_nodes']:3d} cost={row['cost'] or float('nan'):8.3f} "
                f"consistent={row['consistent']} modes={'->'.join(row['modes'])} "
                f"times={row['switch_times']}",
                flush=True,
            )
        runs.extend(rows)
        med = {
            key: statistics.median(r[key] for r in rows)
            for key in ("wall_time", "n_evaluations", "n_nodes", "n_goal_nodes")
        }
        costs = [r["cost"] for r in rows if r["cost"] is not None]
        med["cost"] = statistics.median(costs) if costs else None
        med["min_cost"] = min(costs) if costs else None
        med["max_wall_time"] = max(r["wall_time"] for r in rows)
        med["all_consistent"] = all(r["consistent"] for r in rows)
        medians[it_max] = med
        print(
            f"it_max={it_max:3d} MEDIAN wall={med['wall_time']:.3f}s (max "
            f"{med['max_wall_time']:.3f}s) evals={med['n_evaluations']} nodes={med['n_nodes']} "
            f"cost={med['cost']:.3f} (best {med['min_cost']:.3f}) "
            f"consistent={med['all_consistent']}",
            flush=True,
        )
    return {"runs": runs, "medians": medians}


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns 1 if the it_max = 10 median exceeds the 2 s target."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--it-max", type=int, nargs="+", default=[2, 10])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--precheck", action="store_true", help="check (24)-(28) first")
    parser.add_argument("--json", help="write the runs and medians to this file")
    args = parser.parse_args(argv)
    core = pin_to_one_core()
    print(f"pinned to core {core}", flush=True)
    out = run(args.it_max, args.seeds, precheck=args.precheck)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)
    ten = out["medians"].get(10)
    if ten is not None:
        ok = ten["wall_time"] <= TARGET_SECONDS
        verdict = "met" if ok else "MISSED"
        print(f"target it_max=10 <= {TARGET_SECONDS:.1f} s on one core: {verdict}")
        return 0 if ok else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
