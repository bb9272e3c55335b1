"""Build the dexterous tier from the reachable-set study: tasks that need more than rolling.

``python -m experiments.dexterous_tier [--config experiments/configs/dexterous_tier.yaml]
[--records results/reachable_set/records.jsonl] [--out wag_gym/envs/data/dexterous_tier.json]
[--checks results/dexterous_tier/checks.jsonl] [--quick]`` reads the study's records
(:mod:`experiments.reachable_set`) and keeps:

* **dexterous** tasks: draws that rolling alone does not solve from any grasp the study tried
  (lever (ii) unsolved) and that a lever with further decisions solves. Each is then checked
  again, and dropped if a check fails:

  1. *rolling from more grasps*: the rolling-only search (the study's (ii), on its
     ``rolling_grid``) from up to ``verify_grasps`` further admissible grasps, spread at least
     ``verify_delta`` rad apart, finds nothing (so that "pick a better grasp" is not the
     answer);
  2. *the tier's env solves it*: :func:`baselines.search.decision_search` on the environment
     with the tier's ``env_kwargs`` (the ``WholeArmGraspDexterous*`` ids' decisions), from the
     grasp of the study's plan, finds a plan (``search_max_evaluations``, ``first_found``).

* **rolling** tasks for contrast: draws the all-rolling plan in one segment solves from the
  derived grasp, in seed order, at most ``rolling_fraction`` of the tier.

The tasks are split in seed order within each kind: every ``held_out_every``-th task is
``held_out`` (the benchmark's), the others ``train`` (the pool the agents learn on). The output
is the package's :data:`wag_gym.envs.task_family.DEXTEROUS_TIER_FILE` (read by
:func:`~wag_gym.envs.task_family.dexterous_task`), with a header naming the machine, the
commit, the config and its SHA-256, the records' SHA-256 and the wall time, and a per-draw
``rejected`` list with the reason of every candidate that a check dropped. ``--figures`` gets
the whole-arm figures (:func:`whole_arm_figures`: snapshots like the paper's fig. 11, the
torques and forces) of a held-out tier plan with first links touching, executed in PyBullet.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from experiments import CONFIG_DIR

__all__ = ["TIER_CONFIG", "CONFIG_KEYS", "build", "whole_arm_figures", "main"]

#: The builder's config.
TIER_CONFIG = CONFIG_DIR / "dexterous_tier.yaml"

#: Keys of the config.
CONFIG_KEYS = (
    "verify_grasps",
    "verify_delta",
    "search_grid",
    "search_max_evaluations",
    "null_levels",
    "env_kwargs",
    "rolling_fraction",
    "held_out_every",
    "max_candidates",
)

#: The levers that count as "more than rolling", in the study's order.
_DEXTEROUS_LEVERS = ("modes", "modes_grasps", "event_decisions", "redundancy", "switch_on_move")


def _solving_plan(rec: dict, key: str) -> dict:
    """The plan of lever ``key`` on ``rec``, following ``inherited`` links to the lever that
    searched it."""
    plan = rec["levers"][key]["plan"]
    while plan is not None and "inherited" in plan:
        plan = rec["levers"][plan["inherited"]]["plan"]
    return plan


def _admissible_index(task, theta) -> int:
    from wag_gym.grasp import admissible_grasps

    for i, c in enumerate(admissible_grasps(task)):
        if np.array_equal(c.theta, theta):
            return i
    raise ValueError("the study's grasp is not among the task's admissible grasps")


def _rolling_from_more_grasps(draw, study: dict, cfg: dict) -> int | None:
    """Index (in the spread list) of a grasp from which a rolling-only plan reaches the goal."""
    from baselines.policies import exhaustive_search
    from experiments.reachable_set import diverse_grasps
    from wag_gym.grasp import admissible_grasps

    cands = admissible_grasps(draw.task)
    grasps = diverse_grasps(draw.grasp.theta, cands, cfg["verify_grasps"], cfg["verify_delta"])
    for g, cand in enumerate(grasps):
        res = exhaustive_search(
            draw.task,
            cand.theta,
            grid=study["rolling_grid"],
            min_segment=min(study["min_segment"], study["rolling_grid"]),
            max_segments=study["max_segments"],
            torque_limit=study["torque_limit"],
            max_evaluations=study["rolling_max_evaluations"],
            mode_filter=lambda m: m.n_sliding == 0,
            first_found=True,
        )
        if res.found:
            return g
    return None


def _tier_env_solves(draw, grasp, study: dict, cfg: dict):
    from baselines.search import decision_search
    from wag_gym.envs.whole_arm_grasp import WholeArmGraspEnv

    env = WholeArmGraspEnv(
        physics="model",
        torque_limit=study["torque_limit"],
        min_segment=study["min_segment"],
        max_decisions=study["max_segments"],
        **cfg["env_kwargs"],
    )
    env.reset(options={"task": draw.task, "grasp": grasp})
    return decision_search(
        env,
        grid=cfg["search_grid"],
        null_levels=cfg["null_levels"],
        max_evaluations=cfg["search_max_evaluations"],
        first_found=True,
    )


def _check_candidate(rec: dict, study: dict, cfg: dict) -> dict:
    """The checks of one dexterous candidate: ``{"wide_seed", "entry"}`` when it is kept,
    ``{"wide_seed", "why"}`` when a check drops it."""
    from experiments.reachable_set import diverse_grasps, least_capability, plan_text
    from wag_gym.envs.task_family import seeded_wide_task
    from wag_gym.grasp import admissible_grasps

    start = time.perf_counter()
    seed = rec["seed"]
    draw = seeded_wide_task(seed)
    lever = least_capability(rec)
    plan = _solving_plan(rec, lever)
    spread = diverse_grasps(
        draw.grasp.theta, admissible_grasps(draw.task), study["grasps"], study["grasp_delta"]
    )
    grasp = spread[plan["grasp"]]
    g = _rolling_from_more_grasps(draw, study, cfg)
    if g is not None:
        why = f"rolling solves from grasp {g}"
        return {"wide_seed": seed, "why": why, "wall_time": time.perf_counter() - start}
    res = _tier_env_solves(draw, grasp, study, cfg)
    if not res.found:
        return {
            "wide_seed": seed,
            "why": f"the tier's env found no plan in {res.n_evaluations} evaluations",
            "wall_time": time.perf_counter() - start,
        }
    derived = np.array_equal(grasp.theta, draw.grasp.theta)
    entry = {
        "wide_seed": seed,
        "grasp": -1 if derived else _admissible_index(draw.task, grasp.theta),
        "theta": [float(v) for v in grasp.theta],
        "kind": "dexterous",
        "solved_by": lever,
        "plan": plan_text(plan),
        "tier_plan": " ".join(res.modes),
        "tier_plan_cost": res.cost,
        "tier_plan_actions": [[int(i), *(float(v) for v in p)] for i, p in res.actions],
    }
    return {"wide_seed": seed, "entry": entry, "wall_time": time.perf_counter() - start}


def build(
    cfg: dict, records_path: str | Path, out: str | Path, command: str, checks: str | Path
) -> dict:
    """Select, check and split the tier; write ``out``; return the written document.

    ``checks``: a JSON-lines file of the candidates' checks, appended as each finishes; a rerun
    with the same settings resumes from it (only new candidates are checked).
    """
    from experiments.provenance import file_sha256, machine_info, utc_now
    from experiments.reachable_set import least_capability, plan_text, read_records
    from wag_gym.envs.task_family import seeded_wide_task

    start = time.perf_counter()
    records_path = Path(records_path)
    records = read_records(records_path)
    study = records[0]["key"]["settings"]
    dexterous, rolling, rejected = [], [], []
    candidates = [
        r
        for r in records
        if not r["levers"]["rolling_grasps"]["solved"] and least_capability(r) in _DEXTEROUS_LEVERS
    ][: cfg["max_candidates"]]
    checks_path = Path(checks)
    key = {"settings": {k: cfg[k] for k in CONFIG_KEYS if k != "max_candidates"}, "study": study}
    done = {}
    if checks_path.is_file():
        for line in checks_path.read_text().splitlines():
            try:
                c = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut by an interrupted run
            if c.get("key") == key:
                done[c["wide_seed"]] = c
    checks_path.parent.mkdir(parents=True, exist_ok=True)
    with checks_path.open("w") as fh:
        for c in done.values():
            fh.write(json.dumps(c) + "\n")
    for rec in candidates:
        if rec["seed"] not in done:
            c = {"key": key, **_check_candidate(rec, study, cfg)}
            done[rec["seed"]] = c
            with checks_path.open("a") as fh:
                fh.write(json.dumps(c) + "\n")
        c = done[rec["seed"]]
        if "why" in c:
            rejected.append({"wide_seed": c["wide_seed"], "why": c["why"]})
        else:
            dexterous.append(c["entry"])
    n_rolling = math.floor(cfg["rolling_fraction"] * len(dexterous) / (1 - cfg["rolling_fraction"]))
    for rec in records:
        if len(rolling) >= n_rolling:
            break
        if rec["levers"]["rolling_1"]["solved"]:
            draw = seeded_wide_task(rec["seed"])
            rolling.append(
                {
                    "wide_seed": rec["seed"],
                    "grasp": -1,
                    "theta": [float(v) for v in draw.grasp.theta],
                    "kind": "rolling",
                    "solved_by": "rolling_1",
                    "plan": plan_text(rec["levers"]["rolling_1"]["plan"]),
                }
            )
    for group in (dexterous, rolling):
        for i, entry in enumerate(group):
            entry["split"] = (
                "held_out" if i % cfg["held_out_every"] == cfg["held_out_every"] - 1 else "train"
            )
    tasks = sorted(dexterous + rolling, key=lambda e: e["wide_seed"])
    doc = {
        "header": {
            "command": command,
            "config": str(cfg["path"]),
            "config_sha256": file_sha256(cfg["path"]),
            "records": str(records_path),
            "records_sha256": file_sha256(records_path),
            "study_settings": study,
            "settings": {k: cfg[k] for k in CONFIG_KEYS},
            "machine": machine_info(),
            "finished": utc_now(),
            "wall_time": time.perf_counter() - start,
            "checks_wall_time": sum(done[r["seed"]].get("wall_time", 0.0) for r in candidates),
            "checks_without_wall_time": sum("wall_time" not in done[r["seed"]] for r in candidates),
            "n_draws": len(records),
            "n_candidates": len(candidates),
            "counts": {
                kind: {
                    s: sum(e["kind"] == kind and e["split"] == s for e in tasks)
                    for s in ("train", "held_out")
                }
                for kind in ("dexterous", "rolling")
            },  # fmt: skip
            "rejected": rejected,
        },
        "tasks": tasks,
    }
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc, indent=1) + "\n")
    return doc


def whole_arm_figures(doc: dict, out_dir: str | Path, physics: str = "pybullet") -> list[Path]:
    """Figures of a whole-arm plan (the paper's fig. 11 and the forces, with first links in
    contact): the tier plan of a held-out dexterous task whose plan has both first links
    touching (else any first link), executed on the tier's env: the first such plan whose
    execution succeeds (plans with both first links first).

    Returns:
        The files written (none when no tier plan uses a first link).
    """
    import gymnasium as gym

    from experiments.figures import episode_figures
    from wag_gym.modes import ContactMode

    tasks = doc["tasks"]
    held = [i for i, e in enumerate(tasks) if e["kind"] == "dexterous" and e["split"] == "held_out"]
    order = [i for i in held if "SSSS" in tasks[i]["tier_plan"]] + [
        i for i in held if any(ContactMode(m).whole_arm for m in tasks[i]["tier_plan"].split())
    ]
    if not order:
        return []
    env = gym.make("WholeArmGraspDexterous-v0", physics=physics)
    for i in dict.fromkeys(order):  # the first whose execution succeeds, else the last tried
        env.reset(options={"task_seed": i})
        for index, u, null in tasks[i]["tier_plan_actions"]:
            _, _, term, _, info = env.step((int(index), np.array([u, null], np.float32)))
            if term:
                break
        if info["is_success"]:
            break
    label = (
        f"tier task {i} (wide draw {tasks[i]['wide_seed']}), plan {tasks[i]['tier_plan']}; "
        f"executed cost {env.unwrapped.episode_cost:.2f}, success {info['is_success']}"
    )
    files = episode_figures(env, None, out_dir, label, suffix=f"_tier{i}", trajectory=False)
    env.close()
    return files


def _check(cfg: dict) -> None:
    from wag_gym.evaluation.config import UsageError

    where = f"config {cfg['path']!r}"
    for key in ("verify_grasps", "search_max_evaluations", "held_out_every", "max_candidates"):
        v = cfg[key]
        if (
            isinstance(v, bool)
            or not isinstance(v, int)
            or v < (2 if key == "held_out_every" else 1)
        ):
            raise UsageError(
                f"{where}: {key} must be an integer >= 1 (held_out_every >= 2), got {v!r}"
            )
    for key in ("verify_delta", "search_grid"):
        v = cfg[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 < v < math.inf:
            raise UsageError(f"{where}: {key} must be a positive number, got {v!r}")
    if not 0 <= cfg["rolling_fraction"] < 1:
        raise UsageError(
            f"{where}: rolling_fraction must be in [0, 1), got {cfg['rolling_fraction']!r}"
        )
    if not isinstance(cfg["env_kwargs"], dict):
        raise UsageError(f"{where}: env_kwargs must be a mapping, got {cfg['env_kwargs']!r}")


def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status."""
    from wag_gym.cli import ArgumentParser, report
    from wag_gym.envs.task_family import DEXTEROUS_TIER_FILE
    from wag_gym.evaluation.config import load_config

    parser = ArgumentParser(
        prog="python -m experiments.dexterous_tier", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--config", default=str(TIER_CONFIG), help="settings (YAML)")
    parser.add_argument(
        "--records", default="results/reachable_set/records.jsonl", help="the study's records"
    )
    parser.add_argument("--out", default=str(DEXTEROUS_TIER_FILE), help="the tier file (JSON)")
    parser.add_argument(
        "--checks",
        default="results/dexterous_tier/checks.jsonl",
        help="the candidates' checks (resumed from when the settings match)",
    )
    parser.add_argument(
        "--figures", default="results/dexterous_tier", help="where the whole-arm figures go"
    )
    parser.add_argument("--no-figures", action="store_true", help="skip the figures")
    parser.add_argument("--quick", action="store_true", help="the config's tiny 'quick' overlay")
    try:
        args = parser.parse_args(argv)
        cfg = load_config(args.config, CONFIG_KEYS, args.quick)
        missing = [k for k in CONFIG_KEYS if k not in cfg]
        if missing:
            raise ValueError(f"config {cfg['path']!r}: missing keys {missing}")
        _check(cfg)
        if not Path(args.records).is_file():
            raise ValueError(
                f"--records {args.records!r} is not a file: run python -m experiments.reachable_set"
            )
        command = "python -m experiments.dexterous_tier" + (" --quick" if args.quick else "")
        doc = build(cfg, args.records, args.out, command, args.checks)
        figures = [] if args.no_figures else whole_arm_figures(doc, args.figures)
    except (ValueError, OSError) as exc:
        return report(exc)
    c = doc["header"]["counts"]
    print(
        f"wrote {args.out} ({doc['header']['wall_time']:.0f} s): dexterous {c['dexterous']}, "
        f"rolling {c['rolling']}, rejected {len(doc['header']['rejected'])}; figures: "
        + (", ".join(str(f) for f in figures) or "none")
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
