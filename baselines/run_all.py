"""Regenerate every baseline result from a committed config.

``python -m baselines.run_all [--config baselines/configs/default.yaml] [--out results/baselines]
[--paper-out DIR] [--no-paper] [--quick]``

Runs every baseline of the config through the one harness (:func:`baselines.harness.evaluate`)
on the default task and on the seeded tasks of the randomized family, then writes into ``--out``:

* ``records.csv``: one row per episode (:class:`~baselines.harness.EpisodeRecord`);
* ``summary.json``: per baseline and task set the numbers of :func:`~baselines.harness.summarize`
  plus the cost ratio to the reference baseline, and the run's metadata;
* ``table.md`` / ``table.csv``: the table (success rate, executed torque cost mean and sample
  std over the successful episodes, planned cost, cost ratio to the reference on the tasks both
  solve, decision wall time per task, inverse-problem evaluations), with a header naming the
  machine, the date, the config and the total run time;
* ``figures/``: for the default task, the transition graph (fig. 10), snapshots (fig. 11) and the
  torques / forces / slip velocities (planned and executed in PyBullet) of the configured
  planner run, and its ``trajectory.csv`` (``env.export_trajectory``);

and the paper reproduction (:mod:`baselines.paper`) into ``--paper-out`` (default
``results/paper`` next to ``--out``). ``--quick`` applies the config's ``quick`` overrides (two
tasks, one seed per baseline, tiny budgets) for the tests.
"""

from __future__ import annotations

import argparse
import copy
import csv
import datetime
import hashlib
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import yaml
from tqdm import tqdm

from baselines import paper
from baselines.figures import episode_figures
from baselines.harness import (
    EpisodeRecord,
    evaluate,
    summarize,
    write_records_csv,
    write_summary_json,
)
from baselines.policies import POLICY_KINDS, PlannerPolicy, make_policy

__all__ = ["load_config", "run", "main", "machine_info", "TABLE_COLUMNS"]

DEFAULT_CONFIG = Path(__file__).parent / "configs" / "default.yaml"

#: Columns of ``table.csv``.
TABLE_COLUMNS = (
    "baseline",
    "task_set",
    "episodes",
    "success_rate",
    "cost_mean",
    "cost_std",
    "planned_cost_mean",
    "cost_ratio_to_reference",
    "planned_ratio_to_reference",
    "ratio_n",
    "wall_time_mean",
    "evaluations_mean",
)


def _seeds_spec(spec) -> list[int]:
    if isinstance(spec, dict):
        unknown = set(spec) - {"start", "stop"}
        if unknown or "stop" not in spec:
            raise ValueError(
                f"task_seeds mapping needs 'stop' (and optional 'start'), got {spec!r}"
            )
        return list(range(int(spec.get("start", 0)), int(spec["stop"])))
    if isinstance(spec, list) and all(isinstance(s, int) and s >= 0 for s in spec):
        return list(spec)
    raise ValueError(f"task_seeds must be a list of integers >= 0 or {{start, stop}}, got {spec!r}")


def load_config(path: str | Path = DEFAULT_CONFIG, quick: bool = False) -> dict:
    """Read and validate a run_all config (see ``baselines/configs/default.yaml``).

    Args:
        path: The YAML file.
        quick: Apply its ``quick`` overrides.

    Returns:
        The config with ``task_seeds`` expanded to a list and every baseline entry normalised to
        ``{name, kind, params, seeds}`` (``seeds`` None for a single run).

    Raises:
        ValueError: for a missing file, unknown keys or kinds, or malformed entries.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"config {str(path)!r} does not exist")
    cfg = yaml.safe_load(path.read_text())
    if not isinstance(cfg, dict):
        raise ValueError(f"config {str(path)!r} must be a mapping")
    known = {"env", "physics", "env_kwargs", "task_seeds", "baselines", "reference", "figures"}
    known |= {"paper", "quick"}
    unknown = set(cfg) - known
    if unknown:
        raise ValueError(f"config {str(path)!r}: unknown keys {sorted(unknown)}")
    cfg = copy.deepcopy(cfg)
    quick_cfg = cfg.pop("quick", {}) or {}
    cfg["task_seeds"] = _seeds_spec(cfg.get("task_seeds", []))
    cfg.setdefault("env", "WholeArmGrasp-v0")
    cfg.setdefault("physics", "pybullet")
    cfg["env_kwargs"] = cfg.get("env_kwargs") or {}
    entries = []
    names = set()
    for e in cfg.get("baselines") or []:
        if not isinstance(e, dict) or "kind" not in e:
            raise ValueError(f"a baseline entry needs a 'kind', got {e!r}")
        bad = set(e) - {"name", "kind", "params", "seeds"}
        if bad:
            raise ValueError(f"baseline entry {e!r}: unknown keys {sorted(bad)}")
        if e["kind"] not in POLICY_KINDS:
            raise ValueError(
                f"unknown baseline kind {e['kind']!r}: expected {sorted(POLICY_KINDS)}"
            )
        name = str(e.get("name", e["kind"]))
        if name in names:
            raise ValueError(f"baseline name {name!r} is used twice")
        names.add(name)
        seeds = e.get("seeds")
        if seeds is not None and (
            not isinstance(seeds, list) or not all(isinstance(s, int) and s >= 0 for s in seeds)
        ):
            raise ValueError(f"baseline {name!r}: seeds must be a list of integers >= 0")
        entries.append(
            {"name": name, "kind": e["kind"], "params": dict(e.get("params") or {}), "seeds": seeds}
        )
    if not entries:
        raise ValueError(f"config {str(path)!r} lists no baselines")
    cfg["baselines"] = entries
    if cfg.get("reference") is not None and cfg["reference"] not in names:
        raise ValueError(f"reference {cfg['reference']!r} is not a baseline name of the config")
    cfg["figures"] = cfg.get("figures") or {"planner": {"it_max": 2, "seed": 0}}
    cfg["paper"] = cfg.get("paper") or {}
    if quick:
        bad = set(quick_cfg) - {"task_seeds", "max_seeds", "params", "figures", "paper", "physics"}
        if bad:
            raise ValueError(f"config {str(path)!r}: unknown quick keys {sorted(bad)}")
        if "task_seeds" in quick_cfg:
            cfg["task_seeds"] = _seeds_spec(quick_cfg["task_seeds"])
        if "physics" in quick_cfg:
            cfg["physics"] = quick_cfg["physics"]
        n = quick_cfg.get("max_seeds")
        for e in cfg["baselines"]:
            e["params"].update((quick_cfg.get("params") or {}).get(e["kind"], {}))
            if n is not None and e["seeds"] is not None:
                e["seeds"] = e["seeds"][: int(n)]
        cfg["figures"] = quick_cfg.get("figures", cfg["figures"])
        cfg["paper"] = quick_cfg.get("paper", cfg["paper"])
    cfg["quick"] = bool(quick)
    try:
        cfg["path"] = str(path.resolve().relative_to(Path.cwd()))
    except ValueError:
        cfg["path"] = str(path)
    return cfg


def _policies(entry: dict):
    """A fresh policy per seed of a config entry (one without seeds: a single policy)."""
    seeds = entry["seeds"] if entry["seeds"] is not None else [None]
    for seed in seeds:
        params = dict(entry["params"])
        if seed is not None:
            params["seed"] = seed
        yield make_policy(entry["kind"], name=entry["name"], **params)


def _ratios(records: list[EpisodeRecord], ref: dict, field: str) -> list[float]:
    out = []
    for r in records:
        base = ref.get(r.task)
        if r.success and base is not None and getattr(base, field) > 0:
            out.append(getattr(r, field) / getattr(base, field))
    return out


def _fmt(v, spec: str = ".2f") -> str:
    return "-" if v is None else format(v, spec)


def machine_info() -> dict:
    """The machine, Python, numpy and the git commit, for the results' headers."""
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=False,
            cwd=Path(__file__).parent,
        ).stdout.strip()
    except OSError:
        commit = ""
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "python": platform.python_version(),
        "cpus": cpus,
        "numpy": np.__version__,
        "commit": commit,
    }


def _figures(cfg: dict, out: Path) -> list[str]:
    """Figures (a)-(c) on the default task: the configured planner run (with its trajectory.csv),
    then the mode sequence of every ``agent`` entry, drawn the same way."""
    p = cfg["figures"]["planner"]
    planner = PlannerPolicy(it_max=int(p["it_max"]), seed=int(p["seed"]))
    runs = [(planner, f"planner it_max = {planner.it_max}, seed {planner.seed}", "_default")]
    for e in cfg["baselines"]:
        if e["kind"] == "agent":
            runs.append(
                (make_policy("agent", name=e["name"], **e["params"]), e["name"], f"_{e['name']}")
            )
    written: list[str] = []
    for policy, what, suffix in runs:

        def draw(env, record, policy=policy, what=what, suffix=suffix) -> None:
            label = (
                f"default task, {what}; executed cost {record.cost:.2f}, success {record.success}"
            )
            planner_run = isinstance(policy, PlannerPolicy)
            result = policy.result if planner_run else None
            files = episode_figures(
                env, result, out / "figures", label, suffix=suffix, trajectory=planner_run
            )
            written.extend(str(f) for f in files)

        evaluate(
            policy,
            cfg["env"],
            None,
            physics=cfg["physics"],
            env_kwargs=cfg["env_kwargs"],
            on_episode=draw,
        )
    return written


def _table(cfg: dict, records: dict[str, list[EpisodeRecord]]) -> tuple[list[dict], dict]:
    ref_name = cfg.get("reference")
    ref = {}
    if ref_name:
        ref = {r.task: r for r in records[ref_name] if r.success}
    rows, summary = [], {}
    random_set = f"{len(cfg['task_seeds'])} random tasks"
    for entry in cfg["baselines"]:
        name = entry["name"]
        summary[name] = {}
        for task_set, recs in (
            ("default", [r for r in records[name] if r.task_seed is None]),
            (random_set, [r for r in records[name] if r.task_seed is not None]),
        ):
            if not recs:
                continue
            s = summarize(recs)
            cr = _ratios(recs, ref, "cost")
            pr = _ratios(recs, ref, "planned_cost")
            s["cost_ratio_to_reference"] = float(np.mean(cr)) if cr else None
            s["planned_ratio_to_reference"] = float(np.mean(pr)) if pr else None
            s["ratio_n"] = len(cr)
            s["kind"] = entry["kind"]
            s["params"] = entry["params"]
            s["seeds"] = entry["seeds"]
            summary[name][task_set] = s
            rows.append(
                {
                    "baseline": name,
                    "task_set": task_set,
                    "episodes": s["n_episodes"],
                    "success_rate": s["success_rate"],
                    "cost_mean": s["cost_mean"],
                    "cost_std": s["cost_std"],
                    "planned_cost_mean": s["planned_cost_mean"],
                    "cost_ratio_to_reference": s["cost_ratio_to_reference"],
                    "planned_ratio_to_reference": s["planned_ratio_to_reference"],
                    "ratio_n": s["ratio_n"],
                    "wall_time_mean": s["wall_time_mean"],
                    "evaluations_mean": s["evaluations_mean"],
                }
            )
    return rows, summary


def _agent_description(run: str) -> str:
    """What a trained run is: algorithm, training env id, seed and steps (its config.yaml)."""
    config = yaml.safe_load((Path(run) / "config.yaml").read_text())
    return (
        f": {config['algo']} trained on {config['env_id']}, seed {config['seed']}, "
        f"{config['num_timesteps']} steps"
    )


def _markdown(cfg: dict, rows: list[dict], meta: dict) -> str:
    m = meta["machine"]
    desc = {
        e["name"]: e["kind"]
        + (f" {e['params']}" if e["params"] else "")
        + (f", seeds {e['seeds']}" if e["seeds"] is not None else "")
        + (_agent_description(e["params"]["run"]) if e["kind"] == "agent" else "")
        for e in cfg["baselines"]
    }
    lines = [
        "# Baselines on WholeArmGrasp-v0",
        "",
        f"- date: {meta['date']}",
        f"- machine: {m['platform']}, {m['processor']}, {m['cpus']} CPU(s), Python {m['python']}, "
        f"numpy {m['numpy']}" + (f", commit {m['commit']}" if m["commit"] else ""),
        f"- config: `{meta['config']}` (sha256 {meta['config_sha256'][:12]})"
        + (" with the `quick` overrides" if cfg["quick"] else ""),
        f"- environment: `{cfg['env']}`, physics `{cfg['physics']}`; tasks: the default "
        f"(paper's) task and the randomized family's task seeds {cfg['task_seeds']}",
        f"- total run time: {meta['run_time']:.1f} s (baselines {meta['baselines_time']:.1f} s, "
        f"figures {meta['figures_time']:.1f} s, paper reproduction {meta['paper_time']:.1f} s)",
        "",
        "Cost: executed torque cost int tau^T tau dt (eq. 31) of the torques applied in "
        f"{cfg['physics']}, no failure penalty; mean and sample std over the successful episodes "
        "(episodes = tasks x policy seeds). Planned: the model cost of the same segments. "
        f"Ratio: mean of cost / `{cfg.get('reference')}` cost over the episodes whose task both "
        "solved (n). Wall: decision time per task (policy reset + act: planning), the simulation "
        "excluded. Evaluations: inverse-problem solves (`solve_segment`) by the policy per task.",
        "",
        "| baseline | task set | episodes | success | cost mean \u00b1 std | planned | ratio (n) | "
        "planned ratio | wall [s] | evaluations |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        cost = "-" if r["cost_mean"] is None else f"{r['cost_mean']:.2f} \u00b1 {r['cost_std']:.2f}"
        lines.append(
            f"| {r['baseline']} | {r['task_set']} | {r['episodes']} | "
            f"{100 * r['success_rate']:.0f} % | {cost} | {_fmt(r['planned_cost_mean'])} | "
            f"{_fmt(r['cost_ratio_to_reference'], '.3f')} ({r['ratio_n']}) | "
            f"{_fmt(r['planned_ratio_to_reference'], '.3f')} | {r['wall_time_mean']:.3f} | "
            f"{_fmt(r['evaluations_mean'], '.0f')} |"
        )
    unsolved = sorted(
        set.intersection(*[set(t) for t in meta["unsolved"].values()]) if meta["unsolved"] else [],
        key=lambda t: (t != "default", int(t.split(":")[1]) if ":" in t else -1),
    )
    lines += [
        "",
        "Tasks no baseline solved: " + (", ".join(unsolved) if unsolved else "none") + ".",
    ]
    lines += ["", "Baselines:", ""]
    lines += [f"- `{k}`: {v}" for k, v in desc.items()]
    lines += [
        "",
        "Figures of the default task in `figures/`: `transition_graph_default.png` (fig. 10), "
        "`snapshots_default.png` (fig. 11), `forces_default.png` of the planner; the same "
        "`*_{name}.png` for every agent (its mode sequence as a one-path graph); per-episode "
        "records in `records.csv`.",
        "",
    ]
    return "\n".join(lines)


def run(
    config: str | Path = DEFAULT_CONFIG,
    out: str | Path = "results/baselines",
    quick: bool = False,
    paper_out: str | Path | None = None,
    with_paper: bool = True,
) -> dict:
    """Run every baseline of ``config`` and write the results (see the module docstring).

    Args:
        config: The YAML config.
        out: Output directory of the baselines.
        quick: Apply the config's ``quick`` overrides.
        paper_out: Output directory of the paper reproduction (default ``out/../paper``).
        with_paper: Run the paper reproduction.

    Returns:
        The summary written to ``summary.json``.
    """
    start = time.perf_counter()
    cfg = load_config(config, quick)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tasks = [None, *cfg["task_seeds"]]
    units = sum(len(e["seeds"] or [None]) for e in cfg["baselines"]) * len(tasks)
    records: dict[str, list[EpisodeRecord]] = {}
    with tqdm(total=units, desc="baselines", unit="episode", file=sys.stderr) as bar:
        for entry in cfg["baselines"]:
            records[entry["name"]] = []
            for policy in _policies(entry):
                bar.set_postfix_str(f"{entry['name']} seed {getattr(policy, 'seed', '-')}")
                records[entry["name"]] += evaluate(
                    policy,
                    cfg["env"],
                    tasks,
                    physics=cfg["physics"],
                    env_kwargs=cfg["env_kwargs"],
                    on_episode=lambda env, rec: bar.update(1),
                )
    baselines_time = time.perf_counter() - start
    t0 = time.perf_counter()
    figures = _figures(cfg, out)
    figures_time = time.perf_counter() - t0
    paper_time = 0.0
    if with_paper:
        t0 = time.perf_counter()
        paper_dir = Path(paper_out) if paper_out is not None else out.parent / "paper"
        with tqdm(desc="paper", unit="plan", file=sys.stderr) as bar:
            paper.run(paper_dir, progress=bar.update, **cfg["paper"])
        paper_time = time.perf_counter() - t0
    all_records = [r for name in records for r in records[name]]
    write_records_csv(all_records, out / "records.csv")
    rows, summary = _table(cfg, records)
    config_text = Path(cfg["path"]).read_bytes()
    meta = {
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "machine": machine_info(),
        "config": cfg["path"],
        "config_sha256": hashlib.sha256(config_text).hexdigest(),
        "quick": cfg["quick"],
        "run_time": time.perf_counter() - start,
        "baselines_time": baselines_time,
        "figures_time": figures_time,
        "paper_time": paper_time,
        "figures": figures,
        "task_seeds": cfg["task_seeds"],
        "physics": cfg["physics"],
        "env": cfg["env"],
        "unsolved": {
            name: sorted({r.task for r in recs} - {r.task for r in recs if r.success})
            for name, recs in records.items()
        },
    }
    with (out / "table.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=TABLE_COLUMNS)
        w.writeheader()
        w.writerows(rows)
    (out / "table.md").write_text(_markdown(cfg, rows, meta))
    result = {"meta": meta, "baselines": summary}
    write_summary_json(result, out / "summary.json")
    return result


def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m baselines.run_all", description=__doc__)
    parser.add_argument("--config", default=str(DEFAULT_CONFIG))
    parser.add_argument("--out", default="results/baselines")
    parser.add_argument("--paper-out", default=None, help="default: OUT/../paper")
    parser.add_argument("--no-paper", action="store_true", help="skip the paper reproduction")
    parser.add_argument("--quick", action="store_true", help="the config's tiny 'quick' run")
    args = parser.parse_args(argv)
    try:
        res = run(args.config, args.out, args.quick, args.paper_out, not args.no_paper)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.out}/table.md ({res['meta']['run_time']:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
