"""Benchmark of the inverse problem: compiled kernel vs the straightforward numpy + qpsolvers path.

    python -m experiments.speed.inverse [--repeats 20] [--reference-repeats 3]

Evaluates the default task's full 2 s all-rolling plan at the default time step and integrator
(RK4, ``task.dt``) with both engines in the same run, pinned to one core, and prints the median
wall time per plan and per instant, their ratio and the relative cost difference. Target: a full
plan in <= 25 ms median with the cost equal to the reference's to 1e-6 relative.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

from wag_gym.grasp import initial_grasp
from wag_gym.plan import evaluate_plan
from wag_gym.task import DEFAULT_TASK


def _time(fn, repeats: int) -> tuple[float, object]:
    times = []
    result = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(
        prog="python -m experiments.speed.inverse", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--reference-repeats", type=int, default=3)
    args = parser.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    task = DEFAULT_TASK
    theta0 = initial_grasp(task).theta

    def plan(engine: str):
        return lambda: evaluate_plan(task, ["-R-R"], [], theta0=theta0, engine=engine)

    plan("compiled")()  # compile / load the numba cache outside the timing
    fast_t, fast = _time(plan("compiled"), args.repeats)
    ref_t, ref = _time(plan("reference"), args.reference_repeats)
    n = len(fast.t)
    report = {
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, "
        f"python {platform.python_version()}",
        "plan": f"default task, -R-R over [0, 2 s], dt = {task.dt:g} s, RK4",
        "instants": n,
        "feasible": fast.feasible,
        "compiled_ms_per_plan": 1e3 * fast_t,
        "compiled_us_per_instant": 1e6 * fast_t / n,
        "reference_ms_per_plan": 1e3 * ref_t,
        "reference_us_per_instant": 1e6 * ref_t / len(ref.t),
        "speedup": ref_t / fast_t,
        "cost_compiled": fast.cost,
        "cost_reference": ref.cost,
        "cost_relative_difference": abs(fast.cost - ref.cost) / abs(ref.cost),
        "target_ms": 25.0,
    }
    print(f"instants per plan          {n}")
    print(
        f"compiled  (numba, closed-form QP)   {report['compiled_ms_per_plan']:8.2f} ms/plan "
        f"{report['compiled_us_per_instant']:8.2f} us/instant"
    )
    print(
        f"reference (numpy + qpsolvers daqp)  {report['reference_ms_per_plan']:8.2f} ms/plan "
        f"{report['reference_us_per_instant']:8.2f} us/instant"
    )
    print(
        f"speed-up  {report['speedup']:.1f}x   cost {fast.cost:.9f} vs {ref.cost:.9f} "
        f"(relative difference {report['cost_relative_difference']:.2e})"
    )
    print(f"target: <= 25 ms per plan -> {'met' if fast_t <= 0.025 else 'NOT met'}")
    print(json.dumps(report))
    return report


if __name__ == "__main__":
    main()
