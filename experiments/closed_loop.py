"""The closed loop under model-plant mismatch (issue 10): open-loop replays against re-planning.

    python -m experiments.closed_loop [--config CONFIG] [--out results/closed_loop] [--quick]

The config (``experiments/configs/closed_loop.yaml``) has ``sections``, each a benchmark config
(:func:`experiments.benchmark.normalize_config`: ``env``, ``env_kwargs``, ``task_seeds``,
``env_seeds``, ``policies`` with per-entry ``env_kwargs``) plus a ``title``, run through the
benchmark's own loop (:func:`experiments.benchmark.evaluate_entries`, the one harness), a
``figure`` and optionally ``targets``. A config may name a ``base`` config (a path relative to
it) that it is deep-merged over, so that a smaller run (``closed_loop_small.yaml``) states only
what it changes; the projected time of the base's full run is then reported from the measured
time per episode.
Writes into ``--out``:

* ``table.md``: per section, policy and task set: success, executed cost (eq. 31) over the
  successes, the pose error at the goal (position [mm], angle [deg], over the successes), the
  decision time per episode, the segments its search solved per episode (inverse problems of
  the model: where a search's decision time goes), and the largest gap [mm] and rolling slip
  [mm/s] at a decision start (what the constraint stabilisation absorbs); the closed-vs-open
  comparison of every policy run both ways in a section; and a header naming the machine, the
  commit, the config and the wall time;
* ``summary.json``: the same numbers (:func:`~wag_gym.evaluation.harness.summarize` per row)
  and the run's metadata; ``records_{section}.csv``: one row per episode;
* ``trajectories.png``: planned against executed object trajectories of the ``figure``'s two
  runs (``open`` and ``closed``, each labelled with the feedback it ran with) under the same
  mismatch draw;
* ``versus_{section}.png``, with the config's optional ``targets`` (``cost_ratio``,
  ``times_faster``, ``success``): per section with ``versus``, each policy's cost ratio
  against how many times faster it decides than each ``versus`` policy, the targets' region
  drawn (:func:`experiments.figures.plot_versus_targets`).

Bad arguments print one line and exit with status 2.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

from experiments import CONFIG_DIR
from experiments.sweep import add_backend_arguments, backend_from_args
from wag_gym.cli import ArgumentParser

__all__ = ["DEFAULT_CONFIG", "CONFIG_KEYS", "load_closed_loop_config", "run", "main"]

DEFAULT_CONFIG = CONFIG_DIR / "closed_loop.yaml"

#: Keys of a closed-loop config.
CONFIG_KEYS = ("base", "sections", "figure", "targets")
#: Keys of its optional targets (drawn in the versus figures).
TARGET_KEYS = ("cost_ratio", "times_faster", "success")
#: Keys of its figure.
FIGURE_KEYS = {"env", "task_seed", "env_seed", "open", "closed"}
#: Keys of each of the figure's runs.
RUN_KEYS = {"name", "kind", "params", "env_kwargs"}


def load_closed_loop_config(path: str | Path = DEFAULT_CONFIG, quick: bool = False) -> dict:
    """Read and validate a closed-loop config (see the module docstring).

    Args:
        path: The YAML file.
        quick: Apply its (and its base's) ``quick`` overlay.

    Returns:
        The config: ``sections`` as ``{name: normalised benchmark config with "title"}``,
        ``figure``, ``path``, ``quick``, and ``base`` / ``base_units`` (episodes per section
        of the base's run) when it names a base.

    Raises:
        UsageError: for a missing file, unknown keys, or malformed sections or figure.
    """
    from experiments.benchmark import episode_units
    from wag_gym.evaluation.config import UsageError, deep_merge, load_config

    cfg = load_config(path, CONFIG_KEYS, quick)
    where = f"config {cfg['path']!r}"
    base_units = None
    if cfg.get("base") is not None:
        base_path = Path(path).parent / str(cfg["base"])
        base = load_config(base_path, CONFIG_KEYS, quick)
        if base.get("base") is not None:
            raise UsageError(f"{where}: its base {str(cfg['base'])!r} names a base itself")
        base_units = {
            name: len(episode_units(_section(sec, name, f"config {base['path']!r}")))
            for name, sec in (base.get("sections") or {}).items()
        }
        own = {k: v for k, v in cfg.items() if k not in ("path", "quick", "base")}
        cfg = {**deep_merge(base, own), "path": cfg["path"], "base": base["path"]}
    sections = cfg.get("sections")
    if not isinstance(sections, dict) or not sections:
        raise UsageError(f"{where}: 'sections' must map section names to benchmark configs")
    cfg["sections"] = {name: _section(sec, name, where) for name, sec in sections.items()}
    cfg["base_units"] = base_units
    fig = cfg.get("figure")
    if (
        not isinstance(fig, dict)
        or set(fig) - FIGURE_KEYS
        or not {"env", "open", "closed"} <= set(fig)
    ):
        raise UsageError(
            f"{where}: 'figure' must be a mapping with env, open and closed (optional task_seed, "
            f"env_seed), got {fig!r}"
        )
    for key in ("open", "closed"):
        spec = fig[key]
        if not isinstance(spec, dict) or "kind" not in spec or set(spec) - RUN_KEYS:
            raise UsageError(
                f"{where}: figure.{key} must be a policy entry {{kind, params, env_kwargs}}, "
                f"got {spec!r}"
            )
    for key in ("task_seed", "env_seed"):
        value = fig.get(key)
        if value is not None and (isinstance(value, bool) or not isinstance(value, int)):
            raise UsageError(f"{where}: figure.{key} must be an integer or null, got {value!r}")
    targets = cfg.get("targets")
    if targets is not None:
        if not isinstance(targets, dict) or set(targets) != set(TARGET_KEYS):
            raise UsageError(
                f"{where}: 'targets' must be a mapping of exactly {', '.join(TARGET_KEYS)}, got "
                f"{targets!r}"
            )
        for key, value in targets.items():
            bad = isinstance(value, bool) or not isinstance(value, (int, float))
            if bad or not value > 0 or (key == "success" and value > 1):
                raise UsageError(
                    f"{where}: targets.{key} must be a number > 0"
                    + (" and <= 1 (a success rate)" if key == "success" else "")
                    + f", got {value!r}"
                )
        cfg["targets"] = {k: float(v) for k, v in targets.items()}
    return cfg


def _section(sec, name: str, where: str) -> dict:
    from experiments.benchmark import normalize_config
    from wag_gym.evaluation.config import UsageError

    if not isinstance(sec, dict):
        raise UsageError(f"{where}: section {name!r} must be a mapping")
    out = normalize_config(
        {k: v for k, v in sec.items() if k != "title"}, f"{where}: section {name!r}"
    )
    out["title"] = str(sec.get("title", name))
    return out


def _feedback(env_id: str, *env_kwargs: dict | None) -> str:
    """The feedback episodes of ``env_id`` run with under ``env_kwargs`` (its default, then
    each mapping of kwargs over it), as the tables name it."""
    import gymnasium as gym

    import wag_gym  # noqa: F401  (registers the ids)

    kwargs = dict(gym.spec(env_id).kwargs)
    for extra in env_kwargs:
        kwargs.update(extra or {})
    return str(kwargs.get("feedback", "open"))


def _entry_feedback(section: dict, entry: dict) -> str:
    """The feedback a section's entry ran with."""
    return _feedback(section["env"], section["env_kwargs"], entry["env_kwargs"])


def _figure_feedback(fig: dict, key: str) -> str:
    """The feedback the figure's ``key`` run executes with."""
    return _feedback(fig["env"], fig[key].get("env_kwargs"))


def _pairs(section: dict, summary: dict) -> list[dict]:
    """Closed (or fallback) against open loop for every policy (same kind and params) run both
    ways."""
    out = []
    entries = section["policies"]
    for closed in entries:
        if _entry_feedback(section, closed) == "open":
            continue
        for opened in entries:
            same = (opened["kind"], opened["params"]) == (closed["kind"], closed["params"])
            if not same or _entry_feedback(section, opened) != "open":
                continue
            for task_set, c in summary[closed["name"]].items():
                o = summary[opened["name"]].get(task_set)
                if o is None:
                    continue
                cost = None
                if c["cost_mean"] is not None and o["cost_mean"]:
                    cost = c["cost_mean"] / o["cost_mean"] - 1.0
                out.append(
                    {
                        "closed": closed["name"],
                        "open": opened["name"],
                        "task_set": task_set,
                        "success_closed": c["success_rate"],
                        "success_open": o["success_rate"],
                        "cost_closed": c["cost_mean"],
                        "cost_open": o["cost_mean"],
                        "cost_change": cost,
                    }
                )
    return out


def _fmt(value, spec: str = ".2f", scale: float = 1.0) -> str:
    return "-" if value is None else format(scale * value, spec)


def _markdown(cfg: dict, tables: dict, meta: dict) -> str:
    from experiments.benchmark import describe_entry, versus_markdown

    m = meta["machine"]
    lines = [
        "# Closed loop under model-plant mismatch",
        "",
        f"- date: {meta['date']}",
        f"- machine: {m['platform']}, {m['processor']}, {m['cpus']} CPU(s), Python {m['python']}, "
        f"numpy {m['numpy']}" + (f", commit {m['commit']}" if m["commit"] else ""),
        f"- config: `{meta['config']}` (sha256 {meta['config_sha256'][:12]})"
        + (
            f", over its base `{cfg['base']}` (sha256 {meta['base_sha256'][:12]})"
            if cfg.get("base")
            else ""
        )
        + (" with the `quick` overlay" if cfg["quick"] else ""),
        f"- wall time: {meta['run_time']:.1f} s (figure {meta['figure_time']:.1f} s)",
        *(f"- section {name}: {text}" for name, text in meta["sweeps"].items()),
    ]
    if meta.get("projected_full_run_time") is not None:
        lines.append(
            f"- the base config's full run: {meta['base_episodes']} episodes, projected "
            f"{meta['projected_full_run_time']:.0f} s from this run's mean episode time per "
            "policy and section"
        )
    lines += [
        "",
        "Success: the object within 5 mm / 1 deg of the goal at t_goal. Cost: executed torque "
        "cost int tau^T tau dt (eq. 31) of the torques applied in PyBullet, mean \u00b1 sample std "
        "over the successes. Goal error: the measured final pose's distance from the goal, over "
        "the successes. Decision: the policy's computing time per episode (planning), the "
        "simulation excluded. Segments: the model segments (inverse problems) its search solved "
        "per episode (- for a policy that solves none). Gap / slip: the largest gap of a "
        "contact and slip of a rolling contact of the model at a decision start, over all "
        "episodes (closed loop: at the measured state; open loop: at the model's own state).",
    ]
    for name, sec in cfg["sections"].items():
        rows, _, pairs, versus, drawn = tables[name]
        lines += [
            "",
            f"## {sec['title']}",
            "",
            f"`{sec['env']}`"
            + (f", env kwargs {sec['env_kwargs']}" if sec["env_kwargs"] else "")
            + f"; tasks: the default task and {sec['task_set']}"
            + (f"; mismatch seeds {sec['env_seeds']} per task" if sec["env_seeds"] else "")
            + (
                f", task N's seeds shifted by {sec['env_seed_stride']} (N + 1)"
                if sec["env_seed_stride"]
                else ""
            ),
            "",
            "| policy | feedback | task set | episodes | success | cost | goal error [mm / deg] "
            "| decision [s] | segments | gap [mm] | slip [mm/s] |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in rows:
            s = r["summary"]
            cost = (
                "-"
                if s["cost_mean"] is None
                else f"{s['cost_mean']:.2f} \u00b1 {s['cost_std']:.2f}"
            )
            lines.append(
                f"| {r['policy']} | {r['feedback']} | {r['task_set']} | {s['n_episodes']} | "
                f"{100 * s['success_rate']:.0f} % | {cost} | "
                f"{_fmt(s['goal_error_mm_mean'])} / {_fmt(s['goal_error_deg_mean'], '.3f')} | "
                f"{s['wall_time_mean']:.3f} | {_fmt(s['evaluations_mean'], '.1f')} | "
                f"{_fmt(s['start_gap_max'], '.3f', 1e3)} | "
                f"{_fmt(s['start_slip_max'], '.3f', 1e3)} |"
            )
        if pairs:
            lines += ["", "Closed against open loop (same policy):", ""]
            for p in pairs:
                change = "-" if p["cost_change"] is None else f"{100 * p['cost_change']:+.1f} %"
                lines.append(
                    f"- `{p['closed']}` vs `{p['open']}` ({p['task_set']}): success "
                    f"{100 * p['success_closed']:.0f} % vs {100 * p['success_open']:.0f} %, cost "
                    f"{_fmt(p['cost_closed'])} vs {_fmt(p['cost_open'])} ({change})"
                )
        lines += versus_markdown(versus, sec["task_set"])
        if drawn is not None:
            t = cfg["targets"]
            lines += [
                "",
                f"`{drawn.name}`: each policy's cost ratio against how many times faster it "
                f"decides, with the targets (at least {t['times_faster']:g} times faster, a cost "
                f"ratio of at most {t['cost_ratio']:g}; filled: a success of at least "
                f"{t['success']:.0%} on the {sec['task_set']}).",
            ]
        lines += ["", "Policies:", ""]
        lines += [f"- `{e['name']}`: {describe_entry(e)}" for e in sec["policies"]]
    f = cfg["figure"]
    lines += [
        "",
        f"`trajectories.png`: planned against executed object trajectories on `{f['env']}`, "
        f"task {'default' if f.get('task_seed') is None else f['task_seed']}, mismatch seed "
        f"{f.get('env_seed')}: `{f['open'].get('name', f['open']['kind'])}` (feedback "
        f"{_figure_feedback(f, 'open')}) and `{f['closed'].get('name', f['closed']['kind'])}` "
        f"(feedback {_figure_feedback(f, 'closed')}). Per-episode records in "
        "`records_{section}.csv`.",
        "",
    ]
    return "\n".join(lines)


def _versus_figure(name: str, sec: dict, summary: dict, versus: dict, targets: dict, out: Path):
    """Section ``name``'s cost ratios against its decision-time ratios to each ``versus``
    policy, with the targets (``versus_{name}.png``); None when no policy has both ratios (no
    ``versus``, or no episode both solve)."""
    from experiments.figures import plot_versus_targets

    columns = []
    for other, against in versus.items():
        points = [
            {**v, "name": policy, "success": summary[policy][sec["task_set"]]["success_rate"]}
            for policy, v in against.items()
            if v["ratio"] is not None and v["speedup"] is not None
        ]
        if points:
            columns.append((other, points))
    if not columns:
        return None
    return plot_versus_targets(
        columns, targets, out / f"versus_{name}.png", f"{sec['title']}: {sec['task_set']}"
    )


def _figure(fig: dict, out: Path) -> Path:
    """The planned-vs-executed figure of the config's two runs under the same mismatch."""
    from baselines.policies import make_policy
    from experiments.figures import plot_planned_vs_executed
    from wag_gym.evaluation.harness import evaluate

    runs = []
    for key in ("open", "closed"):
        spec = fig[key]
        policy = make_policy(spec["kind"], **(spec.get("params") or {}))
        label = f"{spec.get('name', spec['kind'])} (feedback {_figure_feedback(fig, key)})"
        captured = {}

        def keep(env, record, captured=captured) -> None:
            captured["segments"] = list(env.unwrapped.segments)
            captured["record"] = record

        evaluate(
            policy,
            fig["env"],
            [fig.get("task_seed")],
            env_kwargs=spec.get("env_kwargs") or {},
            on_episode=keep,
            env_seeds=None if fig.get("env_seed") is None else [fig["env_seed"]],
        )
        r = captured["record"]
        outcome = (
            f"success, executed cost {r.cost:.2f}, goal error {r.goal_error_mm:.2f} mm / "
            f"{r.goal_error_deg:.2f} deg"
            if r.success
            else f"failed: {r.failure[:70]}"
        )
        runs.append((label, captured["segments"], outcome))
    task = "default task" if fig.get("task_seed") is None else f"task {fig['task_seed']}"
    return plot_planned_vs_executed(
        runs,
        out / "trajectories.png",
        f"{fig['env']}, {task}, mismatch seed {fig.get('env_seed')}: planned (dashed) against "
        "executed (solid) object trajectories",
    )


def run(
    config: str | Path = DEFAULT_CONFIG,
    out: str | Path = "results/closed_loop",
    quick: bool = False,
    backend=None,
    resume: bool = False,
) -> dict:
    """Run every section of ``config`` and write the results (see the module docstring).

    Args:
        config: The YAML config.
        out: Output directory.
        quick: Apply the config's ``quick`` overlay.
        backend: Where the episodes run (:class:`experiments.sweep.Backend`; default in
            process).
        resume: Keep the episodes of ``out/units_SECTION.jsonl`` whose unit is unchanged.

    Returns:
        The summary written to ``summary.json``.
    """
    from experiments.benchmark import (
        episode_units,
        evaluate_entries,
        summary_table,
        sweep_text,
        versus_rows,
    )
    from experiments.provenance import file_sha256, machine_info, utc_now
    from experiments.sweep import UnitStore
    from wag_gym.cli import writable_dir
    from wag_gym.evaluation.harness import write_records_csv, write_summary_json

    start = time.perf_counter()
    cfg = load_closed_loop_config(config, quick)
    out = writable_dir(out)
    units = sum(len(episode_units(sec)) for sec in cfg["sections"].values())
    tables, sections, sweeps, projected = {}, {}, {}, 0.0
    for name, sec in cfg["sections"].items():
        store = UnitStore(out / f"units_{name}.jsonl").start(resume)
        records, sweep = evaluate_entries(sec, backend, store, desc=f"closed loop: {name}")
        sweeps[name] = sweep_text(dataclasses.asdict(sweep))
        write_records_csv(
            [r for recs in records.values() for r in recs], out / f"records_{name}.csv"
        )
        table_rows, summary = summary_table(sec, records)
        rows = []
        for row in table_rows:
            entry = next(e for e in sec["policies"] if e["name"] == row["policy"])
            s = summary[row["policy"]][row["task_set"]]
            rows.append(
                {
                    "policy": row["policy"],
                    "task_set": row["task_set"],
                    "feedback": _entry_feedback(sec, entry),
                    "summary": s,
                }
            )
        pairs = _pairs(sec, summary)
        versus = versus_rows(sec, records)
        drawn = None
        if cfg.get("targets") is not None:
            drawn = _versus_figure(name, sec, summary, versus, cfg["targets"], out)
        tables[name] = (rows, summary, pairs, versus, drawn)
        sections[name] = {"title": sec["title"], "policies": summary, "closed_vs_open": pairs,
                          "versus": versus,
                          "versus_figure": None if drawn is None else str(drawn)}  # fmt: skip
        if cfg["base_units"] is not None:
            per_episode = [
                sum(r.episode_time for r in recs) / len(recs) for recs in records.values()
            ]
            share = cfg["base_units"].get(name, 0) / len(sec["policies"])
            projected += share * sum(per_episode)
    t0 = time.perf_counter()
    figure = _figure(cfg["figure"], out)
    figure_time = time.perf_counter() - t0
    meta = {
        "date": utc_now(),
        "machine": machine_info(),
        "config": cfg["path"],
        "config_sha256": file_sha256(config),
        "base": cfg.get("base"),
        "base_sha256": None if cfg.get("base") is None else file_sha256(cfg["base"]),
        "quick": cfg["quick"],
        "run_time": time.perf_counter() - start,
        "figure_time": figure_time,
        "figure": str(figure),
        "episodes": units,
        "sweeps": sweeps,
        "base_episodes": None if cfg["base_units"] is None else sum(cfg["base_units"].values()),
        "projected_full_run_time": None if cfg["base_units"] is None else projected,
    }
    (out / "table.md").write_text(_markdown(cfg, tables, meta))
    result = {"meta": meta, "sections": sections}
    write_summary_json(result, out / "summary.json")
    return result


def parser() -> ArgumentParser:
    """The command line's parser (see the module docstring)."""
    p = ArgumentParser(
        prog="python -m experiments.closed_loop",
        description="The closed loop under model-plant mismatch: open-loop replays against the "
        "receding-horizon planner; writes table.md, summary.json, records and figures.",
    )
    p.add_argument("--config", default=str(DEFAULT_CONFIG), help="closed-loop config (YAML)")
    p.add_argument("--out", default="results/closed_loop", help="output directory")
    p.add_argument("--quick", action="store_true", help="the config's tiny 'quick' overlay")
    add_backend_arguments(p, store="OUT/units_SECTION.jsonl")
    return p


def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status."""
    from wag_gym.cli import report

    try:
        args = parser().parse_args(argv)
        res = run(args.config, args.out, args.quick, backend_from_args(args), args.resume)
    except ValueError as exc:  # UsageError and the checks of the configs' values
        return report(exc)
    print(f"wrote {args.out}/table.md ({res['meta']['run_time']:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
