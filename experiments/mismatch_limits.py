"""What limits the closed loop under model-plant mismatch: the plant's physics or the execution.

``python -m experiments.mismatch_limits [--config experiments/configs/mismatch_limits.yaml]
[--out results/mismatch_limits] [--quick] [--resume] [--ray [--workers N] | --ray-address ADDR]``

Under model-plant mismatch (:mod:`wag_gym.envs.mismatch`) a policy plans with the nominal model
while PyBullet simulates a plant with another object mass, inertia, friction and link radius.
Two measures, on the closed-loop table's tasks and plant draws (the default task and the tier's
held-out tasks, the same env seeds), tell apart what stops the policies there:

1. **What the plants admit.** For every task and plant draw, the tier's decision search
   (:func:`baselines.search.decision_search` on the env's own decisions, the first plan found,
   in the model) on the task **as the plant has it**, for each *variant* of the config: the
   model with the plant's values of some drawn quantities (``fields``: ``object_mass``,
   ``object_inertia``, ``mu``; ``mu`` scales ``link_mu`` too). The variant with no fields is the
   nominal task (the tier's own check). The link radius stays nominal: the tier's grasp was
   derived for it, and an offset beyond the solver's gap tolerance (1 mm) fails every start.
   A draw the search finds no plan for (within ``max_evaluations`` on the ``grid``; an
   incomplete search is flagged) is one no policy can be expected to solve in the model's
   mechanics: the fraction admitted bounds a closed-loop policy's success from the physics.
   For each records file in ``compare`` the table gives every policy's success over all
   episodes and over the admitted ones.
2. **What breaks the execution.** One policy (``execution.policy``, a planner) in PyBullet on
   the held-out tasks, for each *plant* of the config: a fixed plant with one drawn quantity at
   its range's edge and the rest nominal (``mismatch=PlantDraw(...)``), or ``drawn``: the
   episodes' own draws. Each runs with each *execution*: the feedback (``open``: replay the
   plan; ``closed``: every decision from the measured state; ``fallback``: from the measured
   state where the model admits it, else from the planned one) and the executor's PD gains
   (:class:`wag_gym.sim.executor.ExecutionSettings`). Success and executed cost say which
   quantity breaks the plan in the plant, and whether stiffer tracking absorbs it.

Outputs in ``--out``: ``table.md``, ``summary.json``, ``records.csv`` (the first measure),
``execution.csv`` (the second) and ``units.jsonl`` (one line per unit as it finishes;
``--resume`` keeps the finished ones). Their headers name the machine, the commit, the config
and its SHA-256 and the wall time.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import sys
import time
from pathlib import Path

from experiments import CONFIG_DIR, study_main

__all__ = [
    "VARIANT_FIELDS",
    "plant_model_task",
    "bound_episode",
    "execution_episode",
    "run",
    "main",
]

#: The study's config.
DEFAULT_CONFIG = CONFIG_DIR / "mismatch_limits.yaml"

CONFIG_KEYS = (
    "env",
    "task_seeds",
    "env_seeds",
    "env_seed_stride",
    "include_default",
    "grid",
    "max_evaluations",
    "null_levels",
    "variants",
    "compare",
    "execution",
)

#: The drawn quantities a variant's model may take from the plant.
VARIANT_FIELDS = ("object_mass", "object_inertia", "mu")


def plant_model_task(task, plant, fields):
    """``task`` with the plant's values of ``fields`` (a subset of :data:`VARIANT_FIELDS`).

    Args:
        task: The model's task (:class:`~wag_gym.task.TaskParams`).
        plant: The episode's :class:`~wag_gym.envs.mismatch.PlantDraw`.
        fields: Which drawn quantities to take; ``mu`` takes the friction factor of every
            coefficient (``mu`` and ``link_mu``).

    Returns:
        The task; everything else (the link radius, the poses) is ``task``'s.

    Raises:
        ValueError: for a field outside :data:`VARIANT_FIELDS`.
    """
    bad = [f for f in fields if f not in VARIANT_FIELDS]
    if bad:
        raise ValueError(f"variant fields must be among {VARIANT_FIELDS}, got {bad}")
    drawn = plant.plant_task(task)
    changes = {f: getattr(drawn, f) for f in fields}
    if "mu" in fields:
        changes["link_mu"] = drawn.link_mu
    return task.replace(**changes)


def bound_episode(spec: dict) -> dict:
    """One unit: every variant's search on one task and plant draw.

    Args:
        spec: ``{env, task_seed, env_seed, grid, max_evaluations, null_levels, variants}``
            (``task_seed`` None: the default task; ``env_seed`` the reset seed, the stride
            already applied).

    Returns:
        ``{task, task_seed, env_seed, plant, variants: {name: {found, complete, n_evaluations,
        wall_time, failure, modes}}}``.
    """
    import gymnasium as gym

    import wag_gym  # noqa: F401  (registers the ids)
    from baselines.search import decision_search
    from experiments.reachable_set import BestAttempt
    from wag_gym.evaluation.harness import task_label

    env = gym.make(spec["env"], physics="model").unwrapped
    try:
        seed = spec["task_seed"]
        options = {"task_family": "default"} if seed is None else {"task_seed": seed}
        env.reset(seed=spec["env_seed"], options=options)
        if env.plant is None:
            raise ValueError(f"{spec['env']} has no model-plant mismatch (a *Mismatch* id)")
        plant, task, grasp = env.plant, env.task, env.grasp
        out = {}
        for variant in spec["variants"]:
            start = time.perf_counter()
            env.reset(
                options={"task": plant_model_task(task, plant, variant["fields"]), "grasp": grasp}
            )
            observer = BestAttempt(env.torque_limit, task.t_goal)
            res = decision_search(
                env,
                grid=spec["grid"],
                null_levels=spec["null_levels"],
                max_evaluations=spec["max_evaluations"],
                first_found=True,
                observer=observer.from_info,
            )
            out[variant["name"]] = {
                "found": bool(res.found),
                "complete": bool(res.complete),
                "n_evaluations": int(res.n_evaluations),
                "wall_time": time.perf_counter() - start,
                "failure": None if res.found else observer.best,
                "modes": " ".join(res.modes) if res.found else "",
            }
        return {
            "task": task_label(seed),
            "task_seed": seed,
            "env_seed": spec["env_seed"],
            "plant": plant.as_dict(),
            "variants": out,
        }
    finally:
        env.close()


def execution_episode(spec: dict) -> dict:
    """One unit of the second measure: the execution policy on one task in PyBullet.

    Args:
        spec: ``{env, task_seed, env_seed, plant, feedback, kp, kd, policy}``: ``plant`` None
            for the episode's own draw (``reset(seed=env_seed)``), else a fixed plant's
            overrides of :data:`wag_gym.envs.mismatch.NOMINAL_PLANT`; ``policy``
            ``{kind, params}``.

    Returns:
        The episode's :class:`~wag_gym.evaluation.harness.EpisodeRecord` as a dict.
    """
    from baselines.policies import make_policy
    from wag_gym.envs.mismatch import NOMINAL_PLANT
    from wag_gym.evaluation.harness import evaluate
    from wag_gym.sim.executor import ExecutionSettings

    kwargs = {
        "feedback": spec["feedback"],
        "execution_settings": ExecutionSettings(kp=spec["kp"], kd=spec["kd"]),
    }
    if spec["plant"] is not None:  # PlantDraw's checks make a listed damping a tuple
        kwargs["mismatch"] = dataclasses.replace(NOMINAL_PLANT, **spec["plant"])
    policy = make_policy(spec["policy"]["kind"], **spec["policy"]["params"])
    (record,) = evaluate(
        policy, spec["env"], [spec["task_seed"]], env_kwargs=kwargs, env_seeds=[spec["env_seed"]]
    )
    return record.as_dict()


def _check_config(cfg: dict) -> dict:
    from experiments.benchmark import _seeds_spec
    from wag_gym.evaluation.config import UsageError

    where = cfg["path"]
    missing = [k for k in CONFIG_KEYS if k not in cfg]
    if missing:
        raise UsageError(f"{where}: missing keys {missing}")
    variants = cfg["variants"]
    if not isinstance(variants, list) or not variants:
        raise UsageError(f"{where}: variants must be a non-empty list, got {variants!r}")
    names = []
    for v in variants:
        if not isinstance(v, dict) or set(v) != {"name", "fields"}:
            raise UsageError(f"{where}: a variant is {{name, fields}}, got {v!r}")
        bad = [f for f in v["fields"] if f not in VARIANT_FIELDS]
        if bad:
            raise UsageError(
                f"{where}: variant {v['name']!r}: fields must be among {VARIANT_FIELDS}, got {bad}"
            )
        names.append(v["name"])
    if len(set(names)) != len(names):
        raise UsageError(f"{where}: variant names must be unique, got {names}")
    seeds = cfg["env_seeds"]
    if not (
        isinstance(seeds, list)
        and seeds
        and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds)
    ):
        raise UsageError(
            f"{where}: env_seeds must be a non-empty list of integers >= 0, got {seeds!r}"
        )
    for key, kind, low in (
        ("env_seed_stride", int, 1),
        ("max_evaluations", int, 1),
        ("grid", float, 1e-6),
    ):
        value = cfg[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or value < low:
            raise UsageError(f"{where}: {key} must be a number >= {low}, got {value!r}")
        cfg[key] = kind(value)
    cfg["task_seeds"] = _seeds_spec(cfg["task_seeds"], f"{where}: task_seeds")
    cfg["null_levels"] = [float(v) for v in cfg["null_levels"]]
    cfg["execution"] = _check_execution(cfg["execution"], where)
    if not isinstance(cfg["compare"], list):
        raise UsageError(
            f"{where}: compare must be a list of records files, got {cfg['compare']!r}"
        )
    return cfg


def _check_execution(ex, where: str) -> dict:
    """The ``execution`` mapping: ``{policy: {kind, params}, plants: [...], executions: [...]}``;
    a plant is ``{name}`` plus overrides of the fields of
    :data:`wag_gym.envs.mismatch.NOMINAL_PLANT`, or ``{name, drawn: true}``;
    an execution is ``{name, feedback, kp, kd}``."""
    from wag_gym.envs.mismatch import PlantDraw
    from wag_gym.evaluation.config import UsageError

    plant_fields = {f.name for f in dataclasses.fields(PlantDraw)}
    if not isinstance(ex, dict) or set(ex) != {"policy", "plants", "executions"}:
        raise UsageError(
            f"{where}: execution must be a mapping of policy, plants and executions, got {ex!r}"
        )
    pol = ex["policy"]
    if not isinstance(pol, dict) or set(pol) != {"kind", "params"}:
        raise UsageError(f"{where}: execution.policy must be {{kind, params}}, got {pol!r}")
    for key, known in (
        ("plants", {"name", "drawn", *plant_fields}),
        ("executions", {"name", "feedback", "kp", "kd"}),
    ):
        items = ex[key]
        if not isinstance(items, list) or not items:
            raise UsageError(f"{where}: execution.{key} must be a non-empty list, got {items!r}")
        for item in items:
            if not isinstance(item, dict) or "name" not in item or set(item) - known:
                raise UsageError(
                    f"{where}: execution.{key}: an entry is {{name}} with keys among "
                    f"{sorted(known - {'name'})}, got {item!r}"
                )
        names = [i["name"] for i in items]
        if len(set(names)) != len(names):
            raise UsageError(f"{where}: execution.{key} names must be unique, got {names}")
    for e in ex["executions"]:
        if e.get("feedback") not in ("open", "closed", "fallback") or not all(
            isinstance(e.get(k), (int, float)) and e[k] >= 0 for k in ("kp", "kd")
        ):
            raise UsageError(
                f"{where}: execution {e['name']!r} needs feedback open, closed or fallback and "
                f"gains kp, kd >= 0, got {e!r}"
            )
    return ex


def episode_specs(cfg: dict) -> list[dict]:
    """One spec per task and plant draw, with the closed-loop table's env seeds (task ``N``'s
    draws shifted by ``env_seed_stride (N + 1)``, the default task's not)."""
    from wag_gym.evaluation.harness import task_env_seed

    tasks = ([None] if cfg["include_default"] else []) + list(cfg["task_seeds"])
    specs = []
    for task in tasks:
        for s in cfg["env_seeds"]:
            specs.append(
                {
                    "env": cfg["env"],
                    "task_seed": task,
                    "env_seed": task_env_seed(s, task, cfg["env_seed_stride"]),
                    "grid": cfg["grid"],
                    "max_evaluations": cfg["max_evaluations"],
                    "null_levels": cfg["null_levels"],
                    "variants": cfg["variants"],
                }
            )
    return specs


def execution_specs(cfg: dict) -> list[dict]:
    """One spec per plant, execution, tier task and env seed of the second measure (a fixed
    plant: the first env seed only, the plant being the same at every reset)."""
    from wag_gym.evaluation.harness import task_env_seed

    ex = cfg["execution"]
    specs = []
    for plant in ex["plants"]:
        drawn = bool(plant.get("drawn"))
        overrides = None if drawn else {k: v for k, v in plant.items() if k != "name"}
        seeds = cfg["env_seeds"] if drawn else cfg["env_seeds"][:1]
        for e in ex["executions"]:
            for task in cfg["task_seeds"]:
                for s in seeds:
                    specs.append(
                        {
                            "env": cfg["env"],
                            "task_seed": task,
                            "env_seed": task_env_seed(s, task, cfg["env_seed_stride"]),
                            "plant": overrides,
                            "plant_name": plant["name"],
                            "feedback": e["feedback"],
                            "kp": float(e["kp"]),
                            "kd": float(e["kd"]),
                            "execution": e["name"],
                            "policy": ex["policy"],
                        }
                    )
    return specs


def _admitted(records: list[dict], variant: str) -> dict[tuple[str, int], bool]:
    return {(r["task"], r["env_seed"]): r["variants"][variant]["found"] for r in records}


def _compare(records: list[dict], variant: str, path: str) -> list[dict]:
    """Per policy of a records CSV: success over the study's episodes it has, and over the
    ones the ``variant``'s plant admits."""
    admitted = _admitted(records, variant)
    rows: dict[str, dict] = {}
    with open(path, newline="") as fh:
        for r in csv.DictReader(fh):
            key = (r["task"], int(r["env_seed"]))
            if key not in admitted:
                continue
            row = rows.setdefault(
                r["policy"],
                {
                    "policy": r["policy"],
                    "records": path,
                    "episodes": 0,
                    "success": 0,
                    "admitted": 0,
                    "admitted_success": 0,
                },
            )
            ok = r["success"] == "True"
            row["episodes"] += 1
            row["success"] += ok
            row["admitted"] += admitted[key]
            row["admitted_success"] += ok and admitted[key]
    return list(rows.values())


def _pct(a: int, b: int) -> str:
    return f"{100.0 * a / b:.0f} % ({a}/{b})" if b else "-"


def _table(summary: dict) -> str:
    m = summary["meta"]
    lines = [
        "# What limits the closed loop under model-plant mismatch",
        "",
        "## What the plants admit",
        "",
        f"`{m['command']}` at commit {m['machine']['commit']}, {m['finished']} UTC, on "
        f"{m['machine']['platform']} ({m['machine']['processor']}, {m['machine']['cpus']} CPUs, "
        f"{m['backend']}); wall time {m['wall_time']:.0f} s ({m['unit_wall_time']:.0f} s of unit "
        f"time, {m['resumed']} units resumed). Config `{m['config']}` (SHA-256 "
        f"{m['config_sha256'][:12]}): `{m['env']}`, {m['tasks']}, env seeds {m['env_seeds']} "
        f"(task N's + {m['env_seed_stride']} (N + 1): the closed-loop table's draws); "
        "decision search, first plan found, grid "
        f"{m['grid']} s, at most {m['max_evaluations']} evaluations, null levels "
        f"{m['null_levels']}.",
        "",
        "A variant is the model with the plant's values of its fields (the link radius stays "
        "nominal). Admitted: the search found a plan from the task's grasp. Incomplete: the "
        "budget stopped a search that found nothing (counted as not admitted).",
        "",
        "| variant | model takes from the plant | episodes admitted | default task | tier tasks "
        "| incomplete | mean evaluations | mean wall [s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for v in summary["variants"]:
        lines.append(
            f"| {v['name']} | {', '.join(v['fields']) or '(nothing: the nominal task)'} | "
            f"{_pct(v['admitted'], v['episodes'])} | {_pct(v['default_admitted'], v['default'])} "
            f"| {_pct(v['tier_admitted'], v['tier'])} | {v['incomplete']} | "
            f"{v['mean_evaluations']:.0f} | {v['mean_wall']:.2f} |"
        )
    lines += [
        "",
        f"## Failing condition of the best attempt, episodes `{summary['bound']}` does not admit",
        "",
        "| failure (link) | episodes | median time [s] |",
        "|---|---|---|",
    ]
    for f in summary["failures"]:
        lines.append(f"| {f['name']} (link {f['link']}) | {f['episodes']} | {f['median_time']} |")
    lines += [
        "",
        f"## Policies' success over all episodes and over those `{summary['bound']}` admits",
        "",
        "Success in PyBullet under the drawn plant (the records files' own runs, on the same "
        "tasks and draws).",
        "",
        "| policy | records | success, all episodes | success, admitted episodes |",
        "|---|---|---|---|",
    ]
    for r in summary["policies"]:
        lines.append(
            f"| {r['policy']} | `{r['records']}` | {_pct(r['success'], r['episodes'])} | "
            f"{_pct(r['admitted_success'], r['admitted'])} |"
        )
    ex = summary["execution"]
    pol = ex["policy"]
    lines += [
        "",
        "## What breaks the execution",
        "",
        f"`{pol['kind']}` {pol['params']} in PyBullet on the tier tasks above, under a fixed plant "
        "(one drawn quantity at its range's edge, the rest nominal; the first env seed) or the "
        "episodes' own draws (`drawn`: every env seed). Executions: "
        + "; ".join(
            f"`{e['name']}`: feedback {e['feedback']}, K_p {e['kp']:g} N m/rad, K_d "
            f"{e['kd']:g} N m s/rad"
            for e in ex["executions"]
        )
        + ". Cell: success (successes/episodes), mean executed cost over the successes.",
        "",
        "| plant | " + " | ".join(e["name"] for e in ex["executions"]) + " |",
        "|---|" + "---|" * len(ex["executions"]),
    ]
    for plant in ex["plants"]:
        row = []
        for e in ex["executions"]:
            c = ex["cells"][f"{plant['name']}|{e['name']}"]
            cost = "-" if c["cost"] is None else f"{c['cost']:.1f}"
            row.append(f"{_pct(c['success'], c['episodes'])}, {cost}")
        lines.append(f"| {plant['name']} | " + " | ".join(row) + " |")
    lines += [
        "",
        "Most common failures (count) per plant and execution:",
        "",
        "| plant | execution | failures |",
        "|---|---|---|",
    ]
    for c in ex["cells"].values():
        top = "; ".join(f"{k} ({n})" for k, n in c["failures"][:3]) or "-"
        lines.append(f"| {c['plant']} | {c['execution']} | {top} |")
    return "\n".join(lines) + "\n"


def _summary(records: list[dict], cfg: dict, meta: dict) -> dict:
    import statistics

    variants = []
    for v in cfg["variants"]:
        rows = [r["variants"][v["name"]] for r in records]
        default = [r["variants"][v["name"]] for r in records if r["task_seed"] is None]
        tier = [r["variants"][v["name"]] for r in records if r["task_seed"] is not None]
        variants.append(
            {
                "name": v["name"],
                "fields": list(v["fields"]),
                "episodes": len(rows),
                "admitted": sum(x["found"] for x in rows),
                "default": len(default),
                "default_admitted": sum(x["found"] for x in default),
                "tier": len(tier),
                "tier_admitted": sum(x["found"] for x in tier),
                "incomplete": sum((not x["found"]) and (not x["complete"]) for x in rows),
                "mean_evaluations": statistics.fmean(x["n_evaluations"] for x in rows),
                "mean_wall": statistics.fmean(x["wall_time"] for x in rows),
            }
        )
    # the bound: the variant whose model knows the most of the plant
    bound = max(cfg["variants"], key=lambda v: len(v["fields"]))["name"]
    census: dict[tuple, list[float]] = {}
    for r in records:
        x = r["variants"][bound]
        if not x["found"] and x["failure"] is not None:
            census.setdefault((x["failure"]["name"], x["failure"]["link"]), []).append(
                x["failure"]["time"]
            )
    failures = [
        {
            "name": k[0],
            "link": k[1],
            "episodes": len(t),
            "median_time": round(statistics.median(t), 3),
        }
        for k, t in sorted(census.items(), key=lambda kv: -len(kv[1]))
    ]
    policies = []
    for path in cfg["compare"]:
        policies += _compare(records, bound, path)
    return {
        "meta": meta,
        "variants": variants,
        "bound": bound,
        "failures": failures,
        "policies": policies,
    }


def failure_kind(text: str) -> str:
    """A failure message without its numbers (time, drift, torque) and the refused mode's
    name, so that failures of one kind count together."""
    import re

    text = re.sub(r" at t=[0-9.]+", "", text)
    text = re.sub(r" by [0-9.]+ mm / [0-9.]+ deg", "", text)
    text = re.sub(r"^mode \S+ infeasible", "mode refused", text)
    return re.sub(r"torque [0-9.]+ N m exceeds", "torque exceeds", text)


def _execution_summary(executions: list[dict], cfg: dict) -> dict:
    """Per plant and execution: episodes, successes, the mean executed cost over the successes
    and the failure kinds by count."""
    import collections
    import statistics

    cells = {}
    for plant in cfg["execution"]["plants"]:
        for e in cfg["execution"]["executions"]:
            mine = [
                r for r in executions if r["plant"] == plant["name"] and r["execution"] == e["name"]
            ]
            wins = [r["cost"] for r in mine if r["success"]]
            kinds = collections.Counter(
                failure_kind(r["failure"]) for r in mine if not r["success"]
            )
            cells[f"{plant['name']}|{e['name']}"] = {
                "plant": plant["name"],
                "execution": e["name"],
                "episodes": len(mine),
                "success": len(wins),
                "cost": statistics.fmean(wins) if wins else None,
                "failures": kinds.most_common(),
            }
    return {
        "policy": cfg["execution"]["policy"],
        "plants": cfg["execution"]["plants"],
        "executions": cfg["execution"]["executions"],
        "cells": cells,
    }


def _write_csv(records: list[dict], names: list[str], path: Path) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        head = [
            "task",
            "task_seed",
            "env_seed",
            "mass_scale",
            "inertia_scale",
            "mu_scale",
            "radius_offset_mm",
        ]
        for n in names:
            head += [
                f"{n}_found",
                f"{n}_complete",
                f"{n}_evaluations",
                f"{n}_failure",
                f"{n}_modes",
            ]
        w.writerow(head)
        for r in records:
            p = r["plant"]
            row = [
                r["task"],
                "" if r["task_seed"] is None else r["task_seed"],
                r["env_seed"],
                round(p["object_mass_scale"], 4),
                round(p["object_inertia_scale"], 4),
                round(p["mu_scale"], 4),
                round(1e3 * p["link_radius_offset"], 3),
            ]
            for n in names:
                x = r["variants"][n]
                f = x["failure"]
                row += [
                    int(x["found"]),
                    int(x["complete"]),
                    x["n_evaluations"],
                    "" if f is None else f"{f['name']} (link {f['link']}) at {f['time']}",
                    x["modes"],
                ]
            w.writerow(row)


def run(
    cfg: dict,
    out: str | Path,
    command: str,
    backend=None,
    resume: bool = False,
    progress: bool = True,
) -> dict:
    """Run the study with a checked config and write the outputs (see the module docstring).

    Raises:
        RuntimeError: if an episode's unit raised (the others are in ``units.jsonl``).
    """
    from experiments.provenance import file_sha256, machine_info, utc_now
    from experiments.sweep import Backend, Unit, UnitStore, run_units_checked
    from wag_gym.evaluation.config import display_path

    start = time.perf_counter()
    out = Path(out)
    backend = backend or Backend()
    store = UnitStore(out / "units.jsonl").start(resume)
    specs = episode_specs(cfg)
    units = [
        Unit(f"admits|task={s['task_seed']}|env_seed={s['env_seed']}", bound_episode, (s,))
        for s in specs
    ]
    exec_specs = execution_specs(cfg)
    units += [
        Unit(
            f"execution|{s['plant_name']}|{s['execution']}|task={s['task_seed']}|"
            f"env_seed={s['env_seed']}",
            execution_episode,
            (s,),
        )
        for s in exec_specs
    ]
    results, report = run_units_checked(
        units, backend, store, desc="mismatch limits", progress=progress
    )
    records = results[: len(specs)]
    executions = [
        {**r, "plant": s["plant_name"], "execution": s["execution"]}
        for s, r in zip(exec_specs, results[len(specs) :])
    ]
    task_set = cfg["task_seeds"]
    meta = {
        "command": command,
        "config": display_path(cfg["path"]),
        "config_sha256": file_sha256(cfg["path"]),
        "quick": cfg["quick"],
        "env": cfg["env"],
        "tasks": ("the default task and " if cfg["include_default"] else "")
        + f"{len(task_set)} tier tasks (seeds {', '.join(str(s) for s in task_set)})",
        "env_seeds": cfg["env_seeds"],
        "env_seed_stride": cfg["env_seed_stride"],
        "grid": cfg["grid"],
        "max_evaluations": cfg["max_evaluations"],
        "null_levels": cfg["null_levels"],
        "compare": {p: file_sha256(p)[:12] for p in cfg["compare"]},
        "execution_policy": cfg["execution"]["policy"],
        "machine": machine_info(),
        "finished": utc_now(),
        "backend": report.backend,
        "resumed": report.resumed,
        "unit_wall_time": report.unit_wall_time,
        "wall_time": time.perf_counter() - start,
    }
    summary = _summary(records, cfg, meta)
    summary["execution"] = _execution_summary(executions, cfg)
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps({**summary, "records": records}, indent=1) + "\n")
    (out / "table.md").write_text(_table(summary))
    _write_csv(records, [v["name"] for v in cfg["variants"]], out / "records.csv")
    with (out / "execution.csv").open("w", newline="") as fh:
        keys = [
            "plant",
            "execution",
            "task",
            "env_seed",
            "success",
            "failure",
            "cost",
            "decision_time",
        ]
        w = csv.DictWriter(fh, keys, extrasaction="ignore")
        w.writeheader()
        w.writerows(executions)
    return summary


@study_main
def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status."""
    from experiments import experiment_parser, study_command
    from experiments.sweep import add_backend_arguments, backend_from_args
    from wag_gym.cli import writable_dir
    from wag_gym.evaluation.config import load_config

    parser = experiment_parser(
        "mismatch_limits", __doc__, DEFAULT_CONFIG, "results/mismatch_limits"
    )
    add_backend_arguments(parser, store="OUT/units.jsonl")
    args = parser.parse_args(argv)
    cfg = _check_config(load_config(args.config, CONFIG_KEYS, args.quick))
    out = writable_dir(args.out)
    command = study_command("mismatch_limits", args, cfg, DEFAULT_CONFIG)
    s = run(cfg, out, command, backend_from_args(args), args.resume, not args.no_progress)
    bound = next(v for v in s["variants"] if v["name"] == s["bound"])
    print(
        f"wrote {out}/table.md: {s['bound']} admits {bound['admitted']}/{bound['episodes']} "
        f"episodes ({s['meta']['wall_time']:.0f} s)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
