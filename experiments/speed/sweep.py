"""A benchmark sweep in process against the same sweep on Ray: speed-up, identical records,
resume, and what a large sweep would take.

Run ``python -m experiments.speed.sweep [--config experiments/configs/sweep.yaml] [--workers 2]
[--out results/sweep] [--quick]``. The config is a benchmark config (by default the exhaustive
search on the default task and the 20 held-out tasks of the benchmark, executed in PyBullet).
The script

1. runs its episodes serially in process (:func:`experiments.benchmark.evaluate_entries`, the
   benchmark's own loop) and times the whole sweep;
2. runs them as Ray tasks on a local Ray instance with ``--workers`` CPUs, timed from before
   ``ray.init`` to after ``ray.shutdown``, the start-up included;
3. compares the records field by field: everything but the wall times (``decision_time``,
   ``episode_time``) must be equal, bit for bit (costs, plans, switching times, failures);
4. reruns the Ray sweep on its own store: every unit must resume and nothing be recomputed;
5. measures what this machine allows: the same units on ``--workers`` plain OS processes
   (``concurrent.futures.ProcessPoolExecutor``, spawned, no engine: the ceiling any engine
   could reach with the units as they are), and a pure-Python loop timed alone against
   ``--workers`` copies at once (the CPUs' own concurrency, whatever the code);
6. extrapolates from the measured per-unit times what 1000 tasks x 10 seeds (10,000 units of
   this sweep's kind) would take on N workers: ``units x mean unit time / (N x efficiency) +
   start-up``, with the parallel efficiency and the start-up measured here (a lower bound for
   a cluster, whose nodes add their own start-up and scheduling).

It writes ``table.md`` and ``summary.json`` into ``--out`` and exits with 1 if the records
differ, a unit is recomputed on resume, or the speed-up misses the target (1.7 at 2 workers).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time
from pathlib import Path

from experiments import CONFIG_DIR

__all__ = ["TARGET_SPEEDUP", "WALL_FIELDS", "compare_records", "run", "main"]

SWEEP_CONFIG = CONFIG_DIR / "sweep.yaml"
#: The speed-up the issue asks for at 2 workers on the 2-core machine.
TARGET_SPEEDUP = 1.7
#: Record fields that are wall times (excluded from the comparison).
WALL_FIELDS = ("decision_time", "episode_time")
#: The extrapolation's sweep: 1000 tasks x 10 seeds, on these worker counts.
EXTRAPOLATE_UNITS = 1000 * 10
EXTRAPOLATE_WORKERS = (1, 2, 8, 32, 128)


def compare_records(a: dict[str, list], b: dict[str, list]) -> list[str]:
    """The differences between two benchmark record sets, wall times aside ([] when equal)."""
    diffs = []
    for name in sorted(set(a) | set(b)):
        ra, rb = a.get(name, []), b.get(name, [])
        if len(ra) != len(rb):
            diffs.append(f"{name}: {len(ra)} against {len(rb)} records")
            continue
        for x, y in zip(ra, rb):
            dx, dy = dataclasses.asdict(x), dataclasses.asdict(y)
            for f in dx:
                if f not in WALL_FIELDS and dx[f] != dy[f]:
                    where = f"{name} {x.task} env seed {x.env_seed}"
                    diffs.append(f"{where}: {f} {dx[f]!r} != {dy[f]!r}")
    return diffs


def _loop(n: int = 30_000_000) -> float:
    """Wall time of a pure-Python loop of ``n`` additions [s]."""
    t0 = time.perf_counter()
    x = 0
    for i in range(n):
        x += i
    return time.perf_counter() - t0


def cpu_concurrency(workers: int) -> float:
    """How much faster ``workers`` copies of a CPU-bound loop finish than one after the other:
    ``workers x (time alone) / (slowest time at once)`` (``workers`` on ideal CPUs)."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as pool:
        list(pool.map(_loop, [1000] * workers))  # the processes started before timing
        alone = min(pool.submit(_loop).result() for _ in range(2))
        together = max(pool.map(_loop, [30_000_000] * workers))
    return workers * alone / together


def process_pool_time(units, workers: int) -> float:
    """Wall time of ``units`` on ``workers`` spawned OS processes, start-up included [s]."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    from experiments.sweep import call_unit

    t0 = time.perf_counter()
    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as pool:
        outcomes = list(pool.map(call_unit, [u.fn for u in units], [u.args for u in units]))
    if not all(ok for ok, *_ in outcomes):
        raise RuntimeError("a unit raised on the process pool")
    return time.perf_counter() - t0


def _timed(cfg: dict, backend, store) -> tuple[dict, object, float]:
    from experiments.benchmark import evaluate_entries

    t0 = time.perf_counter()
    records, report = evaluate_entries(cfg, backend, store, desc=backend.describe())
    return records, report, time.perf_counter() - t0


def run(config: str | Path, out: str | Path, workers: int = 2, quick: bool = False) -> dict:
    """Run the comparison (see the module docstring) and write ``table.md`` / ``summary.json``.

    Returns:
        The summary.
    """
    from experiments.benchmark import load_benchmark_config
    from experiments.provenance import file_sha256, machine_info, utc_now
    from experiments.sweep import Backend, UnitStore
    from wag_gym.cli import writable_dir

    cfg = load_benchmark_config(config, quick)
    out = writable_dir(out)
    stores = {n: UnitStore(out / f"units_{n}.jsonl").start(False) for n in ("serial", "ray")}
    serial, s_report, t_serial = _timed(cfg, Backend(), stores["serial"])
    ray_backend = Backend(ray=True, workers=workers)
    ray_records, r_report, t_ray = _timed(cfg, ray_backend, stores["ray"])
    resumed_records, resume_report, t_resume = _timed(cfg, ray_backend, stores["ray"])
    diffs = compare_records(serial, ray_records) + compare_records(serial, resumed_records)
    from experiments.benchmark import episode_units

    t_pool = process_pool_time(episode_units(cfg), workers)
    cpu_ceiling = cpu_concurrency(workers)

    units = s_report.units
    unit_serial = s_report.unit_wall_time / units
    unit_ray = r_report.unit_wall_time / units
    ideal = r_report.unit_wall_time / workers
    startup = max(t_ray - ideal, 0.0)  # the Ray run's time beyond its units' share per worker
    efficiency = s_report.unit_wall_time / r_report.unit_wall_time
    speedup = t_serial / t_ray

    def hours(n: int) -> float:  # one worker: the serial run; more: Ray's efficiency and start-up
        if n == 1:
            return EXTRAPOLATE_UNITS * unit_serial / 3600.0
        return (EXTRAPOLATE_UNITS * unit_serial / (n * efficiency) + startup) / 3600.0

    extrapolation = [{"workers": n, "hours": hours(n)} for n in EXTRAPOLATE_WORKERS]
    summary = {
        "date": utc_now(),
        "machine": machine_info(),
        "config": cfg["path"],
        "config_sha256": file_sha256(config),
        "quick": quick,
        "units": units,
        "workers": workers,
        "serial_time": t_serial,
        "ray_time": t_ray,
        "resume_time": t_resume,
        "speedup": speedup,
        "target_speedup": TARGET_SPEEDUP,
        "process_pool_time": t_pool,
        "process_pool_speedup": t_serial / t_pool,
        "cpu_concurrency": cpu_ceiling,
        "unit_time_serial_mean": unit_serial,
        "unit_time_serial_median": statistics.median(
            r.episode_time for recs in serial.values() for r in recs
        ),
        "unit_time_ray_mean": unit_ray,
        "parallel_efficiency": efficiency,
        "ray_startup_and_tail": startup,
        "identical_records": not diffs,
        "differences": diffs[:20],
        "resumed_units": resume_report.resumed,
        "recomputed_on_resume": units - resume_report.resumed,
        "failed_units": s_report.failed + r_report.failed,
        "extrapolation_units": EXTRAPOLATE_UNITS,
        "extrapolation": extrapolation,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    (out / "table.md").write_text(_markdown(summary, cfg))
    return summary


def _markdown(s: dict, cfg: dict) -> str:
    m = s["machine"]
    policies = ", ".join(e["name"] for e in cfg["policies"])
    lines = [
        "# A benchmark sweep in process and on Ray",
        "",
        f"`python -m experiments.speed.sweep{' --quick' if s['quick'] else ''} --config "
        f"{s['config']} --workers {s['workers']}` at commit {m['commit']}, {s['date']}, on "
        f"{m['platform']} "
        f"({m['processor']}, {m['cpus']} CPUs, Python {m['python']}). Config `{s['config']}` "
        f"(sha256 {s['config_sha256'][:12]}): {policies} on `{cfg['env']}`, physics "
        f"`{cfg['physics']}`, the default task and {cfg['task_set']}: {s['units']} units "
        "(one episode each).",
        "",
        "| run | wall time [s] | units run | mean unit time [s] |",
        "|---|---|---|---|",
        f"| serial, in process | {s['serial_time']:.1f} | {s['units']} | "
        f"{s['unit_time_serial_mean']:.2f} |",
        f"| Ray, {s['workers']} workers (start-up included) | {s['ray_time']:.1f} | {s['units']} | "
        f"{s['unit_time_ray_mean']:.2f} |",
        f"| Ray again on its store (resume) | {s['resume_time']:.1f} | "
        f"{s['recomputed_on_resume']} | - |",
        f"| control: {s['workers']} plain OS processes, no engine | "
        f"{s['process_pool_time']:.1f} | {s['units']} | - |",
        "",
        f"- speed-up of Ray over serial: **{s['speedup']:.2f}** (target {s['target_speedup']}); "
        f"parallel efficiency of the units {s['parallel_efficiency']:.2f} (serial unit time / "
        f"unit time under Ray), start-up and tail {s['ray_startup_and_tail']:.1f} s",
        f"- what the machine allows: the same units on {s['workers']} plain processes "
        f"{s['process_pool_speedup']:.2f} times faster than serial; {s['workers']} copies of a "
        f"pure-Python loop at once {s['cpu_concurrency']:.2f} times the throughput of one "
        f"({s['workers']:.0f} on ideal CPUs)",
        f"- records identical, wall times aside: **{s['identical_records']}**"
        + ("" if s["identical_records"] else f" ({len(s['differences'])} differences)"),
        f"- resume: {s['resumed_units']} of {s['units']} units read back, "
        f"{s['recomputed_on_resume']} recomputed; failed units: {s['failed_units']}",
        "",
        f"Extrapolation to {s['extrapolation_units']:,} units (1000 tasks x 10 seeds of this "
        "kind): units x mean serial unit time / (N x efficiency) + start-up, with this run's "
        "efficiency and start-up (a lower bound on a cluster):",
        "",
        "| workers | hours |",
        "|---|---|",
        *(f"| {e['workers']} | {e['hours']:.2f} |" for e in s["extrapolation"]),
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Command line; returns 1 if a check or the speed-up target fails, 2 on bad arguments."""
    from wag_gym.cli import integer_at_least, report

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=str(SWEEP_CONFIG), help="a benchmark config (YAML)")
    parser.add_argument("--out", default="results/sweep", help="output directory")
    parser.add_argument("--workers", type=integer_at_least(1), default=2)
    parser.add_argument("--quick", action="store_true", help="the config's small 'quick' sweep")
    args = parser.parse_args(argv)
    try:
        s = run(args.config, args.out, args.workers, args.quick)
    except ValueError as exc:
        return report(exc)
    print(
        f"serial {s['serial_time']:.1f} s, ray ({s['workers']} workers) {s['ray_time']:.1f} s: "
        f"speed-up {s['speedup']:.2f} (target {TARGET_SPEEDUP}); identical records "
        f"{s['identical_records']}; recomputed on resume {s['recomputed_on_resume']}"
    )
    for e in s["extrapolation"]:
        n, hours = e["workers"], e["hours"]
        print(f"  {s['extrapolation_units']} units on {n:4d} workers: {hours:.2f} h")
    ok = s["identical_records"] and s["recomputed_on_resume"] == 0 and not s["failed_units"]
    if not args.quick:
        ok = ok and s["speedup"] >= TARGET_SPEEDUP
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
