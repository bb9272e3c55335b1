"""Per-link friction as a lever of the reachable set: the study's hard draws re-solved.

``python -m experiments.link_friction [--config experiments/configs/link_friction.yaml]
[--out results/link_friction] [--quick] [--no-progress]`` reads the reachable-set study's records
(``results/reachable_set/records.jsonl``, :func:`experiments.reachable_set.read_records`; the
study itself is not rerun) and picks the draws whose least capability
(:func:`~experiments.reachable_set.least_capability`) is one of ``select``: by default the
draws the study leaves unsolved and those that only its later levers (iv)-(vii) solve. Each is
drawn again (:func:`wag_gym.envs.task_family.seeded_wide_task`, checked against the record) and,
for every friction setting of ``frictions``, solved with per-link friction
(``TaskParams.link_mu``, docs/modeling.md §4): proximal links ``proximal`` (a number, or
``draw``: the draw's own ``mu``), distal links ``distal``. The grasps are derived again for the
new task, as the study derives them (:func:`wag_gym.grasp.initial_grasp`,
:func:`~wag_gym.grasp.admissible_grasps`, :func:`~experiments.reachable_set.diverse_grasps`):
a padded distal link holds grasps that the draw's ``mu`` does not. Then the levers of ``levers``
(keys of :data:`experiments.reachable_set.CAPABILITIES`, run by their own functions with the
study's settings from its records, changed only by ``overrides``) are tried in order until one
solves the draw. A lever after (iii+) extends its predecessor in the registry and must follow it
in ``levers``.

A draw solved here that the study's full set of levers (vii) leaves unsolved is one more draw
in the reachable set; a draw that the study needed (iv)-(vii) for and a cheaper lever solves here
is a cheaper plan. The levers not run here could solve more, so the counts are lower bounds.

Outputs in ``--out``: ``records.jsonl`` (one record per draw, written as it finishes),
``summary.json`` and ``table.md``, with the machine, the commit, the config and its SHA-256, the
study's records' SHA-256 and the wall time. The ``controls`` settings run only on the draws that
some setting of ``frictions`` solves: whether the per-link split or the friction level solves
them.
"""

from __future__ import annotations

import collections
import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from experiments import CONFIG_DIR

__all__ = ["link_task", "solve_draw", "run", "main"]

#: The experiment's config.
LINK_FRICTION_CONFIG = CONFIG_DIR / "link_friction.yaml"
CONFIG_KEYS = (
    "records", "select", "max_draws", "frictions", "controls", "levers", "overrides", "sizing",
)  # fmt: skip
#: The repository, against which a relative ``records`` path is read.
REPO = Path(__file__).resolve().parents[1]
#: The key of a draw the study leaves unsolved in ``select``.
UNSOLVED = "unsolved"


def link_task(task, proximal, distal: float):
    """``task`` with per-link friction: ``proximal`` on links 0 and 2 (``"draw"``: the task's
    ``mu``), ``distal`` on links 1 and 3 (``TaskParams.link_mu``)."""
    p = task.mu if proximal == "draw" else float(proximal)
    return task.replace(link_mu=(p, float(distal), p, float(distal)))


def _check_config(cfg: dict) -> dict:
    """The config checked (one-line :class:`~wag_gym.evaluation.config.UsageError`)."""
    from experiments.reachable_set import CAPABILITIES
    from experiments.reachable_set import CONFIG_KEYS as STUDY_KEYS
    from wag_gym.evaluation.config import UsageError
    from wag_gym.task import ADMISSIBLE

    where = f"config {cfg['path']!r}"
    for key in CONFIG_KEYS:
        if key not in cfg:
            raise UsageError(f"{where}: missing key {key!r}")
    keys = [c.key for c in CAPABILITIES]
    select = cfg["select"]
    if not (isinstance(select, list) and select and set(select) <= {*keys, UNSOLVED}):
        raise UsageError(
            f"{where}: select must be a non-empty list of {keys + [UNSOLVED]}, got {select!r}"
        )
    n = cfg["max_draws"]
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise UsageError(f"{where}: max_draws must be an integer >= 0 (0: all), got {n!r}")
    levers = cfg["levers"]
    if not (isinstance(levers, list) and levers and set(levers) <= set(keys)):
        raise UsageError(f"{where}: levers must be a non-empty list of {keys}, got {levers!r}")
    for i, key in enumerate(levers):
        j = keys.index(key)
        if j > keys.index("modes_grasps") and keys[j - 1] not in levers[:i]:
            raise UsageError(f"{where}: lever {key!r} extends {keys[j - 1]!r}: list it before")
    lo, hi = ADMISSIBLE["mu"][:2]
    frictions, controls = cfg["frictions"], cfg["controls"] or []
    if not (isinstance(frictions, list) and frictions and isinstance(controls, list)):
        raise UsageError(
            f"{where}: frictions must be a non-empty list and controls a list, got "
            f"{frictions!r}, {controls!r}"
        )
    names = set()
    for s in frictions + controls:
        ok = isinstance(s, dict) and set(s) == {"name", "proximal", "distal"}
        for side in ("proximal", "distal"):
            v = s.get(side) if ok else None
            ok = ok and (
                (side == "proximal" and v == "draw")
                or (isinstance(v, (int, float)) and not isinstance(v, bool) and lo <= v <= hi)
            )
        if not ok or s["name"] in names:
            raise UsageError(
                f"{where}: each friction must be {{name, proximal, distal}} with a unique name and "
                f"coefficients in [{lo:g}, {hi:g}] (proximal may be 'draw'), got {s!r}"
            )
        names.add(s["name"])
    over = cfg["overrides"] or {}
    if not (
        isinstance(over, dict)
        and set(over) <= set(STUDY_KEYS) - {"null_levels"}
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0
                for v in over.values())
    ):  # fmt: skip
        raise UsageError(
            f"{where}: overrides must map numeric keys of the study's config to positive "
            f"numbers, got {over!r}"
        )
    if not isinstance(cfg["sizing"], str):
        raise UsageError(f"{where}: sizing must be a text, got {cfg['sizing']!r}")
    return {**{k: cfg[k] for k in CONFIG_KEYS}, "overrides": over, "controls": controls}


def _lever_record(r) -> dict:
    """A :class:`~experiments.reachable_set.LeverResult` as the study records it."""
    rec = dataclasses.asdict(r)
    if rec["census"] is None:
        del rec["census"]
    return rec


def solve_draw(task, draw, settings: dict, levers: list[str]) -> dict:
    """The levers ``levers`` on ``task`` in order, until one solves it.

    Args:
        task: The task (a draw's, with per-link friction).
        draw: The study's draw (:class:`~wag_gym.envs.task_family.WideDraw`).
        settings: The study's settings (its checked config), with any overrides.
        levers: Capability keys, cheapest first.

    Returns:
        ``{"n_admissible_grasps", "n_grasps_tried", "levers": {key: lever record}, "solved_by"}``
        (``solved_by`` None when no lever solves it; ``no_grasp`` names why no grasp exists).
    """
    from experiments.reachable_set import CAPABILITIES, diverse_grasps
    from wag_gym.grasp import admissible_grasps, initial_grasp

    try:
        derived = initial_grasp(task)
    except ValueError as exc:
        return {"n_admissible_grasps": 0, "no_grasp": str(exc), "levers": {}, "solved_by": None}
    cands = admissible_grasps(task)
    grasps = diverse_grasps(derived.theta, cands, settings["grasps"], settings["grasp_delta"])
    ctx = {"task": task, "draw": draw, "grasps": grasps, "results": {}}
    out = {"n_admissible_grasps": len(cands), "n_grasps_tried": len(grasps), "levers": {}}
    caps = {c.key: c for c in CAPABILITIES}
    out["solved_by"] = None
    for key in levers:
        r = caps[key].run(ctx, settings)
        ctx["results"][key] = r
        out["levers"][key] = _lever_record(r)
        if r.solved:
            out["solved_by"] = key
            break
    return out


def _solve_setting(draw, friction: dict, settings: dict, levers: list[str]) -> dict:
    """:func:`solve_draw` on ``draw``'s task with the per-link ``friction`` setting."""
    t0 = time.perf_counter()
    task = link_task(draw.task, friction["proximal"], friction["distal"])
    res = solve_draw(task, draw, settings, levers)
    res["link_mu"] = list(task.link_mu)
    res["wall_time"] = time.perf_counter() - t0
    return res


def _failure_key(f: dict | None) -> str:
    return "none recorded" if f is None else f"{f['name']} (link {f['link']})"


def _last_failure(res: dict) -> str:
    """The failing condition of a setting's last lever (or why no grasp exists)."""
    if "no_grasp" in res:
        return "NO_ADMISSIBLE_GRASP"
    last = list(res["levers"].values())[-1]
    return _failure_key(last["failure"])


def _summary(records: list[dict], cfg: dict, header: dict) -> dict:
    from experiments.reachable_set import CAPABILITIES

    order = [c.key for c in CAPABILITIES]
    rows = []
    for s in cfg["frictions"]:
        name = s["name"]
        res = [r["frictions"][name] for r in records]
        solved = [r for r, x in zip(records, res) if x["solved_by"] is not None]
        new = [r for r in solved if r["study_least"] is None]
        cheaper = [
            r
            for r in solved
            if r["study_least"] is not None
            and order.index(r["frictions"][name]["solved_by"]) < order.index(r["study_least"])
        ]
        fails = collections.Counter(_last_failure(x) for x in res if x["solved_by"] is None)
        rows.append(
            {
                "name": name,
                "proximal": s["proximal"],
                "distal": s["distal"],
                "solved": len(solved),
                "solved_by": dict(
                    collections.Counter(x["solved_by"] for x in res if x["solved_by"])
                ),
                "new_in_reachable_set": len(new),
                "new_seeds": [r["seed"] for r in new],
                "cheaper_lever": len(cheaper),
                "cheaper_seeds": [r["seed"] for r in cheaper],
                "study_solved_not_here": sum(
                    r["study_least"] is not None and r["frictions"][name]["solved_by"] is None
                    for r in records
                ),
                "unsolved_failures": dict(fails.most_common()),
                "incomplete_searches": sum(
                    not lev["complete"] for x in res for lev in x["levers"].values()
                ),
                "wall_time": float(sum(x["wall_time"] for x in res)),
                "mean_admissible_grasps": float(np.mean([x["n_admissible_grasps"] for x in res])),
            }
        )
    solved_here = [r for r in records if "controls" in r]
    controls = [
        {
            "name": c["name"],
            "proximal": c["proximal"],
            "distal": c["distal"],
            "runs": len(solved_here),
            "solved": sum(r["controls"][c["name"]]["solved_by"] is not None for r in solved_here),
            "solved_seeds": [
                r["seed"] for r in solved_here if r["controls"][c["name"]]["solved_by"]
            ],
        }
        for c in cfg["controls"]
    ]
    lever = cfg["levers"][-1]
    study_fails = collections.Counter(
        _failure_key(r["study_levers"][lever]["failure"])
        for r in records
        if not r["study_levers"][lever]["solved"]
    )
    return {
        **header,
        "n_draws": len(records),
        "study_least": dict(collections.Counter(r["study_least"] or UNSOLVED for r in records)),
        "study_unsolved_failures_at_last_lever": dict(study_fails.most_common()),
        "study_mean_admissible_grasps": float(
            np.mean([r["study_admissible_grasps"] for r in records])
        ),
        "frictions": rows,
        "controls": controls,
    }


def _table(s: dict) -> str:
    from experiments.reachable_set import CAPABILITIES

    labels = {c.key: c.label for c in CAPABILITIES}
    m = s["machine"]
    levers = s["config"]["levers"]
    lever_text = ", then ".join(labels[k] for k in levers)
    n_unsolved = s["study_least"].get(UNSOLVED, 0)
    lines = [
        "# Per-link friction as a lever of the reachable set",
        "",
        f"`{s['command']}` at commit {m['commit']}, {s['finished']} UTC, on {m['platform']} "
        f"({m['processor']}, {m['cpus']} CPUs, one process); wall time {s['wall_time']:.0f} s "
        f"for {s['n_draws']} draws x {len(s['frictions'])} friction settings.",
        f"Config `{s['config_path']}` (SHA-256 {s['config_sha256'][:12]}); the study's records "
        f"`{s['config']['records']}` (SHA-256 {s['records_sha256'][:12]}, "
        f"{s['study_n_draws']} draws).",
        "",
        f"**Draws.** The study's draws whose least capability is one of "
        f"{', '.join(s['config']['select'])}: {s['n_selected']}"
        + (f", the first {s['n_draws']} in seed order" if s["n_draws"] < s["n_selected"] else "")
        + f" (seeds {', '.join(str(v) for v in s['seeds'])}); the study: "
        + ", ".join(f"{k} {v}" for k, v in sorted(s["study_least"].items()))
        + ".",
        f"**Levers.** {lever_text}, in this order until one solves the draw, with the study's "
        f"settings"
        + (
            " except " + ", ".join(f"{k}={v}" for k, v in s["config"]["overrides"].items())
            if s["config"]["overrides"]
            else ""
        )
        + ". Grasps derived again for each setting's task (the padded distal links admit more: "
        f"{s['study_mean_admissible_grasps']:.0f} admissible grasps per draw in the study, "
        + ", ".join(f"{r['mean_admissible_grasps']:.0f} with {r['name']}" for r in s["frictions"])
        + ").",
        f"**Sizing.** {' '.join(s['config']['sizing'].split())}",
        "",
        "| setting | proximal mu | distal mu | solved | by lever | new in the reachable set "
        "(study (vii) unsolved) | cheaper lever than the study's | solved by the study, not here | "
        "incomplete searches | wall [s] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in s["frictions"]:
        by = ", ".join(f"{k} {v}" for k, v in r["solved_by"].items()) or "-"
        lines.append(
            f"| {r['name']} | {r['proximal']} | {r['distal']} | {r['solved']}/{s['n_draws']} | "
            f"{by} | {r['new_in_reachable_set']}/{n_unsolved} | {r['cheaper_lever']} | "
            f"{r['study_solved_not_here']} | {r['incomplete_searches']} | "
            f"{r['wall_time']:.0f} |"
        )
    lines += [
        "",
        "New draws (seeds): "
        + "; ".join(f"{r['name']}: {r['new_seeds'] or 'none'}" for r in s["frictions"])
        + ". Cheaper plans (seeds): "
        + "; ".join(f"{r['name']}: {r['cheaper_seeds'] or 'none'}" for r in s["frictions"])
        + ".",
        *(
            f"Control {c['name']} (proximal {c['proximal']}, distal {c['distal']}), run on the "
            f"{c['runs']} draws some setting solves: solves {c['solved']} "
            f"(seeds {c['solved_seeds'] or 'none'})."
            for c in s["controls"]
        ),
        "",
        "## Failing condition of the best attempt, draws left unsolved",
        "",
        f"At the last lever tried ({labels[levers[-1]]}); the study's column is the same lever "
        "with one mu on the same draws.",
        "",
    ]
    keys = list(s["study_unsolved_failures_at_last_lever"])
    for r in s["frictions"]:
        keys += [k for k in r["unsolved_failures"] if k not in keys]
    head = "| failure (link) | study (one mu) | " + " | ".join(r["name"] for r in s["frictions"])
    lines += [head + " |", "|---" * (2 + len(s["frictions"])) + "|"]
    for k in keys:
        cells = [str(s["study_unsolved_failures_at_last_lever"].get(k, 0))] + [
            str(r["unsolved_failures"].get(k, 0)) for r in s["frictions"]
        ]
        lines.append(f"| {k} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Links: 0 finger 1 link 1, 1 finger 1 link 2, 2 finger 2 link 1, 3 finger 2 link 2; link "
        "None is a condition of the whole mode. The counts are lower bounds on what per-link "
        "friction adds: the levers not run here could solve more draws.",
        "",
    ]
    return "\n".join(lines)


def run(cfg: dict, out: str | Path, command: str, progress: bool = True) -> dict:
    """Run the experiment with a loaded config and write the outputs (module docstring)."""
    from tqdm import tqdm

    from experiments.provenance import file_sha256, machine_info, utc_now
    from experiments.reachable_set import least_capability, read_records
    from wag_gym.envs.task_family import seeded_wide_task

    start = time.perf_counter()
    out = Path(out)
    conf = _check_config(cfg)
    records_path = Path(conf["records"])
    if not records_path.is_absolute():
        records_path = REPO / records_path
    if not records_path.is_file():
        raise ValueError(f"the study's records {str(records_path)!r} do not exist")
    study = read_records(records_path)
    chosen = [r for r in study if (least_capability(r) or UNSOLVED) in conf["select"]]
    n_selected = len(chosen)
    if conf["max_draws"]:
        chosen = chosen[: conf["max_draws"]]
    jl = out / "records.jsonl"
    jl.write_text("")
    records = []
    with tqdm(total=len(chosen), desc="link friction", unit="draw", file=sys.stderr,
              disable=not progress) as bar:  # fmt: skip
        for rec in chosen:
            settings = {**rec["key"]["settings"], **conf["overrides"]}
            draw = seeded_wide_task(rec["seed"])
            if not (
                math.isclose(draw.task.mu, rec["mu"], rel_tol=1e-12)
                and math.isclose(draw.task.q_goal[0], rec["x_goal"], rel_tol=1e-12)
            ):
                raise ValueError(f"seed {rec['seed']}: the draw is not the study's record")
            row = {
                "seed": rec["seed"],
                "mu": rec["mu"],
                "study_least": least_capability(rec),
                "study_admissible_grasps": rec["n_admissible_grasps"],
                "study_levers": {
                    k: {"solved": v["solved"], "failure": v["failure"]}
                    for k, v in rec["levers"].items()
                },
                "run_settings": settings,
                "frictions": {},
            }
            for s in conf["frictions"]:
                row["frictions"][s["name"]] = _solve_setting(draw, s, settings, conf["levers"])
            if any(res["solved_by"] for res in row["frictions"].values()):
                row["controls"] = {
                    c["name"]: _solve_setting(draw, c, settings, conf["levers"])
                    for c in conf["controls"]
                }
            records.append(row)
            with jl.open("a") as fh:
                fh.write(json.dumps(row) + "\n")
            bar.update(1)
    sha = file_sha256(cfg["path"]) if Path(cfg["path"]).is_file() else ""
    wall = time.perf_counter() - start
    header = {
        "command": command,
        "config_path": cfg["path"],
        "config_sha256": sha,
        "quick": cfg.get("quick", False),
        "config": conf,
        "records_sha256": file_sha256(records_path),
        "study_n_draws": len(study),
        "n_selected": n_selected,
        "seeds": [r["seed"] for r in records],
        "machine": machine_info(),
        "finished": utc_now(),
        "wall_time": wall,
    }
    summary = _summary(records, conf, header)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    (out / "table.md").write_text(_table(summary))
    return summary


def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status."""
    from experiments import experiment_parser, study_command
    from wag_gym.cli import report, writable_dir
    from wag_gym.evaluation.config import load_config

    parser = experiment_parser(
        "link_friction", __doc__, LINK_FRICTION_CONFIG, "results/link_friction"
    )
    try:
        args = parser.parse_args(argv)
        cfg = load_config(args.config, CONFIG_KEYS, args.quick)
        _check_config(cfg)
        out = writable_dir(args.out)
        command = study_command("link_friction", args, cfg, LINK_FRICTION_CONFIG)
        s = run(cfg, out, command, progress=not args.no_progress)
    except (ValueError, OSError) as exc:
        return report(exc)
    print(_table(s))
    return 0


if __name__ == "__main__":
    sys.exit(main())
