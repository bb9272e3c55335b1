"""Issue 14's agent targets in one figure: success, cost and decision time of each policy.

    python -m experiments.speed.tradeoff [--config experiments/configs/tradeoff.yaml]
        [--out results/decision_time]

Joins two committed results: a benchmark's ``summary.json`` (success and the executed cost's
ratio to its reference, the exhaustive search, on one task set) and the decision-time runs of
:mod:`experiments.speed.decisions` (each policy's decision time per task on one quiet core, and
that run's planner time). The config names, per point, the benchmark policy and its label in one
of the timing files. The x axis is the policy's decision time as a fraction of its own timing
run's planner time (``ratio``: times below the planner), so points of different runs compare.
The target region is ``ratio >= 100``, a cost ratio within ``cost_target`` of the exhaustive
search and at or below the planner's ratio to it (a proxy: the benchmark's ``versus`` table
compares with the planner on the episodes both solve), and a success at or above
``success_target``: filled
markers meet the success target, hollow ones do not. Writes ``tradeoff.png`` and
``tradeoff.md`` (the points' figures and which targets each meets). Nothing is run; the figure
is as old as its inputs, whose commits the table names.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from experiments import CONFIG_DIR
from experiments.provenance import file_sha256, utc_now
from wag_gym.cli import ArgumentParser, report, writable_dir
from wag_gym.evaluation.config import UsageError, load_config

__all__ = [
    "CONFIG_KEYS",
    "POINT_KEYS",
    "load_tradeoff_config",
    "read_inputs",
    "tradeoff_points",
    "main",
]

DEFAULT_CONFIG = CONFIG_DIR / "tradeoff.yaml"
#: Keys of the config.
CONFIG_KEYS = (
    "benchmark",
    "task_set",
    "planner",
    "timings",
    "points",
    "success_target",
    "cost_target",
    "ratio_target",
)
#: Keys of a point: the benchmark policy, its timing file and row label there, and the family
#: (colour) and search (marker) it is drawn with.
POINT_KEYS = ("policy", "timing", "label", "family", "search")


def load_tradeoff_config(path: str | Path) -> dict:
    """The config, checked: every key known, the files present, every point complete.

    Raises:
        UsageError: for a missing file, an unknown key, a missing timing file or a malformed
            point.
    """
    cfg = load_config(path, CONFIG_KEYS)
    where = f"config {str(path)!r}"
    for key in ("benchmark", "task_set", "planner", "timings", "points"):
        if key not in cfg:
            raise UsageError(f"{where}: {key!r} is missing")
    if not isinstance(cfg["timings"], dict) or not cfg["timings"]:
        raise UsageError(f"{where}: timings must map names to decision-time JSON files")
    for name, file in (("benchmark", cfg["benchmark"]), *cfg["timings"].items()):
        if not Path(file).is_file():
            raise UsageError(f"{where}: {name} file {file!r} does not exist")
    if not isinstance(cfg["points"], list) or not cfg["points"]:
        raise UsageError(f"{where}: points must be a list of mappings of {list(POINT_KEYS)}")
    for point in cfg["points"]:
        if not isinstance(point, dict) or set(point) != set(POINT_KEYS):
            raise UsageError(
                f"{where}: a point must have exactly {list(POINT_KEYS)}, got {point!r}"
            )
        if point["timing"] not in cfg["timings"]:
            raise UsageError(
                f"{where}: point {point['policy']!r} names timing {point['timing']!r}; the "
                f"timings are {sorted(cfg['timings'])}"
            )
    cfg.setdefault("success_target", 0.9)
    cfg.setdefault("cost_target", 1.05)
    cfg.setdefault("ratio_target", 100.0)
    return cfg


def read_inputs(cfg: dict) -> dict:
    """The config's files: ``{"benchmark": its summary.json, "timings": {name: its JSON}}``."""
    return {
        "benchmark": json.loads(Path(cfg["benchmark"]).read_text()),
        "timings": {name: json.loads(Path(f).read_text()) for name, f in cfg["timings"].items()},
    }


def tradeoff_points(cfg: dict, inputs: dict) -> tuple[list[dict], dict]:
    """Each point's ``success``, ``cost_ratio`` (to the benchmark's reference), ``ratio``
    (decision time below its run's planner), ``time`` [s] and the targets it meets; and the
    planner's row of the benchmark.

    Args:
        cfg: :func:`load_tradeoff_config`'s config.
        inputs: :func:`read_inputs` of it.

    Raises:
        UsageError: for a policy or task set the benchmark lacks, or a label a timing file lacks.
    """
    summary = inputs["benchmark"]["policies"]
    timings = inputs["timings"]

    def row(policy: str) -> dict:
        if policy not in summary:
            raise UsageError(f"{cfg['benchmark']} has no policy {policy!r}")
        if cfg["task_set"] not in summary[policy]:
            raise UsageError(
                f"{cfg['benchmark']}: {policy!r} has no task set {cfg['task_set']!r}; it has "
                f"{sorted(summary[policy])}"
            )
        return summary[policy][cfg["task_set"]]

    planner = row(cfg["planner"])
    points = []
    for point in cfg["points"]:
        rows = timings[point["timing"]]["rows"]
        if point["label"] not in rows:
            raise UsageError(
                f"{cfg['timings'][point['timing']]} has no row {point['label']!r} (point "
                f"{point['policy']!r})"
            )
        s, t = row(point["policy"]), rows[point["label"]]
        cost = s["cost_ratio_to_reference"]
        met = {
            "success": s["success_rate"] >= cfg["success_target"],
            "cost": cost is not None
            and cost <= cfg["cost_target"]
            and cost <= planner["cost_ratio_to_reference"],
            "time": t["ratio"] >= cfg["ratio_target"],
        }
        points.append(
            {
                "policy": point["policy"],
                "family": str(point["family"]),
                "search": str(point["search"]),
                "success": s["success_rate"],
                "cost_ratio": cost,
                "time": t["time"],
                "ratio": t["ratio"],
                "met": met,
            }
        )
    return points, planner


def _markdown(cfg: dict, inputs: dict, points: list[dict], planner: dict, figure: str) -> str:
    meta = inputs["benchmark"]["meta"]
    lines = [
        "# Success, cost and decision time against issue 14's agent targets",
        "",
        f"- date: {utc_now()}",
        f"- config: `{cfg['path']}` (sha256 {file_sha256(cfg['path'])[:12]})",
        f"- benchmark: `{cfg['benchmark']}` (commit {meta.get('machine', {}).get('commit', '?')}), "
        f"task set {cfg['task_set']}",
    ]
    for name, file in cfg["timings"].items():
        t = inputs["timings"][name]
        lines.append(
            f"- timing `{name}`: `{file}` (commit {t['machine'].get('commit', '?')}, planner "
            f"{t['planner_time']:.2f} s per task): `{t['command']}`"
        )
    lines += [
        "",
        f"Targets: success >= {cfg['success_target']:.0%}, cost ratio to the exhaustive search "
        f"<= {cfg['cost_target']} and <= {cfg['planner']}'s "
        f"({planner['cost_ratio_to_reference']:.3f}), decision time >= "
        f"{cfg['ratio_target']:.0f} times below the planner (its own timing run's).",
        "",
        "| policy | success | cost / exhaustive | decision time | times below the planner | "
        "targets met |",
        "|---|---|---|---|---|---|",
    ]
    for p in points:
        met = ", ".join(k for k, v in p["met"].items() if v) or "none"
        cost = "-" if p["cost_ratio"] is None else f"{p['cost_ratio']:.3f}"
        lines.append(
            f"| {p['policy']} | {p['success']:.0%} | {cost} | {1e3 * p['time']:.1f} ms | "
            f"{p['ratio']:.0f}× | {met} |"
        )
    every = [p["policy"] for p in points if all(p["met"].values())]
    lines += [
        "",
        f"Every target met by: {', '.join(every) if every else 'no point'}.",
        "",
        f"`{figure}`: the points; filled markers meet the success target.",
        "",
    ]
    return "\n".join(lines)


def _plot(cfg: dict, points: list[dict], planner: dict, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(11.5, 6.5))
    families = list(dict.fromkeys(p["family"] for p in points))
    searches = list(dict.fromkeys(p["search"] for p in points))
    colors = {f: plt.cm.tab10(i % 10) for i, f in enumerate(families)}
    markers = {m: "osD^vP*Xph"[i % 10] for i, m in enumerate(searches)}
    for p in points:
        if p["cost_ratio"] is None:
            continue
        color = colors[p["family"]]
        face = color if p["met"]["success"] else "none"
        ax.scatter(p["ratio"], p["cost_ratio"], s=70, marker=markers[p["search"]], zorder=3,
                   facecolors=face, edgecolors=color)  # fmt: skip
    for f in families:
        ax.scatter([], [], color=colors[f], marker="o", label=f)
    for m in searches:
        ax.scatter([], [], facecolors="none", edgecolors="0.3", marker=markers[m], label=m)
    ax.axvline(cfg["ratio_target"], color="tab:red", ls="--", lw=1.0,
               label=f"{cfg['ratio_target']:.0f}× below the planner")  # fmt: skip
    bound = min(cfg["cost_target"], planner["cost_ratio_to_reference"])
    ax.axhline(bound, color="tab:green", ls="--", lw=1.0,
               label=f"cost ratio {bound:.3f} (within {cfg['cost_target']}, "
                     f"at or below {cfg['planner']})")  # fmt: skip
    ax.axhline(planner["cost_ratio_to_reference"], color="0.5", ls=":", lw=1.0,
               label=f"{cfg['planner']} ({planner['success_rate']:.0%})")  # fmt: skip
    ax.set_xscale("log")
    ax.set_xlabel("decision time: times below the planner (per task, one quiet core)")
    ax.set_ylabel("executed cost / exhaustive search's (tasks both solve)")
    ax.set_title(f"{cfg['task_set']}: filled = success >= {cfg['success_target']:.0%}; the "
                 "targets: right of the red line, below the green one", fontsize=9)  # fmt: skip
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(lw=0.3, which="both")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    """Command line: writes ``OUT/tradeoff.png`` and ``OUT/tradeoff.md``; a bad config or a
    point the inputs lack is one line on stderr and status 2."""
    parser = ArgumentParser(prog="python -m experiments.speed.tradeoff",
                            description=__doc__.splitlines()[0])  # fmt: skip
    parser.add_argument("--config", default=str(DEFAULT_CONFIG), help="settings (YAML)")
    parser.add_argument("--out", default="results/decision_time", help="output directory")
    try:
        args = parser.parse_args(argv)
        cfg = load_tradeoff_config(args.config)
        inputs = read_inputs(cfg)
        points, planner = tradeoff_points(cfg, inputs)
        out = writable_dir(args.out)
    except UsageError as exc:
        return report(exc)
    figure = _plot(cfg, points, planner, out / "tradeoff.png")
    (out / "tradeoff.md").write_text(_markdown(cfg, inputs, points, planner, figure.name))
    print(f"wrote {out / 'tradeoff.md'} and {figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
