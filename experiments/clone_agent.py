"""The dexterous tier's agent by imitation of the encoding's bound plans on many tasks.

    python -m experiments.clone_agent [--config experiments/configs/clone_agent.yaml]
        [--out results/dexterous_clone] [--runs runs/clone_agent] [--ship] [--quick]
        [--resume] [--ray [--workers N]]

:mod:`experiments.agent_limits` separates the causes of the agents' gap on the tier: the
encoding's bound solves 27 of the 28 held-out tasks, but a clone of the bound's plans on the 30
train tasks solves only 13-16 of them. What a policy of this encoding lacks is *tasks to learn
from*, not actions. This script teaches it more:

1. **Demonstrations.** On the tier's train split and on the wide family's draws ``wide_seeds``
   (each from its derived initial grasp, and with ``wide_grasps`` also from some of its
   admissible grasps, as the tier's tasks start),
   :func:`experiments.agent_limits.encoding_bound`: the cheapest plan over the agent's own
   actions, in model physics, replayed through the encoding to record ``(observation, action,
   mask)`` per decision. The draws' seeds must lie outside ``0 .. 199``, the reachable-set
   study's draws from which the tier (its held-out split included) was chosen, so no held-out
   task is taught. One sweep unit per task (:mod:`experiments.sweep`: in process or Ray, stored
   in ``OUT/units.jsonl`` to resume).
2. **Clones.** Per ``bc_seeds`` seed, a fresh MaskablePPO of the agent's config
   (``agents/configs/maskable_ppo.yaml`` for ``env_id``, the network ``net_arch``) fitted to
   every demonstration by :func:`agents.imitation.behaviour_clone`, and saved as a run
   directory ``RUNS/seed_{k}`` in :mod:`agents.train`'s layout (``--ship`` ships ``ship_seed``'s
   to ``agents/pretrained/{env_id}``, as ``python -m agents.ship`` would). The shipped seed is
   fixed in the config, not picked on the held-out split.
3. **Evaluation.** Each clone, the zero-decision plan ``fixed-4`` and the shipped agent on the
   tier's train and held-out splits, through the harness in model physics, and the held-out
   success against the number of wide starts taught (``scaling``: clones of the train split and
   the first ``n`` starts, a draw's starts together). With ``lookahead``, each agent also guides
   a search of the model of each budget (:class:`baselines.policies.GuidedPolicy`); with
   ``pybullet``, every policy also runs on the held-out split in PyBullet. With
   ``rehearsed_lookahead`` (and ``pybullet``), each agent also guides searches that keep only
   plans a nominal PyBullet world executes (``GuidedPolicy(rehearse=True)``), on the held-out
   split in PyBullet; with ``planner`` (``{it_max, seeds}``), the paper's randomized planner
   runs there too, per seed, as the reference of cost (on the tasks both solve) and decision
   time.

With ``rehearse`` the bound keeps only plans that PyBullet also executes
(:class:`baselines.search.Rehearsal`): the clones then learn plans that survive execution, not
the model's cheapest (``experiments/configs/clone_agent_rehearsed.yaml``).

Outputs in ``--out``: ``table.md``, ``summary.json`` (machine, commit, config, wall times) and
``scaling.png`` (held-out success against the starts taught; ``pip install "wag_gym[figures]"``).
"""

from __future__ import annotations

import functools
import json
import sys
import time
from pathlib import Path

import numpy as np

from experiments import CONFIG_DIR, study_main

__all__ = [
    "demonstration_unit",
    "demonstration_units",
    "task_options",
    "save_clone",
    "taught_demonstrations",
    "check_lookahead",
    "evaluate_clones",
    "load_clone_config",
    "check_wide_seeds",
    "model_env",
    "versus_planner",
    "run",
    "main",
]

DEFAULT_CONFIG = CONFIG_DIR / "clone_agent.yaml"
CONFIG_KEYS = (
    "env_id",
    "max_evaluations",
    "wide_seeds",
    "tier_tasks",
    "eval_tasks",
    "bc_seeds",
    "bc_epochs",
    "bc_learning_rate",
    "net_arch",
    "scaling",
    "ship_seed",
)
#: Keys a config may leave out, with their defaults: rehearse (the demonstrations are the bound
#: plans PyBullet executes), wide_grasps (the starts of each wide draw: -1 its derived grasp, k
#: >= 0 its k-th admissible grasp of wag_gym.grasp.admissible_grasps, as the tier's task entries
#: name them), lookahead (the model-segment budgets of
#: baselines.policies.GuidedPolicy the agents are also evaluated with), pybullet (also
#: evaluate on the held-out split in PyBullet), rehearsed_lookahead (budgets of
#: GuidedPolicy(rehearse=True), in PyBullet only) and planner ({it_max, seeds} of the
#: randomized planner, in PyBullet only: the reference of cost and decision time).
OPTIONAL_KEYS = {
    "rehearse": False,
    "wide_grasps": [-1],
    "lookahead": [],
    "pybullet": False,
    "rehearsed_lookahead": [],
    "planner": None,
}


def _study_seeds() -> range:
    """The reachable-set study's draws (``experiments/configs/reachable_set.yaml``): the pool
    the tier, its held-out split included, was chosen from."""
    from wag_gym.evaluation.config import read_yaml

    study = read_yaml(CONFIG_DIR / "reachable_set.yaml")
    return range(study["seed0"], study["seed0"] + study["n_draws"])


def check_wide_seeds(seeds) -> None:
    """Refuse wide-family draws ``[start, stop)`` that are not integers or that overlap the
    reachable-set study's draws, the pool of the tier's held-out split.

    Raises:
        UsageError: naming the bad value.
    """
    from wag_gym.evaluation.config import UsageError

    if not (isinstance(seeds, list) and len(seeds) == 2
            and all(isinstance(k, int) and not isinstance(k, bool) for k in seeds)
            and 0 <= seeds[0] < seeds[1]):  # fmt: skip
        raise UsageError(f"wide_seeds must be [start, stop) integers, got {seeds!r}")
    study = _study_seeds()
    if seeds[0] < study.stop and seeds[1] > study.start:
        raise UsageError(
            f"wide_seeds {seeds} overlap the reachable-set study's draws "
            f"{study.start}..{study.stop - 1}, from which the held-out tier was chosen"
        )


@functools.lru_cache(maxsize=2)
def model_env(env_id: str):
    """The encoded env ``env_id`` in model physics (one per id and process)."""
    import gymnasium as gym

    import wag_gym  # noqa: F401 (registers the ids)

    return gym.make(env_id, physics="model")


def task_options(spec: dict) -> dict | None:
    """The reset options of a demonstration unit's task (``source``, ``seed`` and optionally
    ``grasp``, as :func:`demonstration_unit` takes them); None for a wide draw with fewer
    admissible grasps than ``grasp + 1``."""
    from wag_gym.envs.task_family import seeded_wide_task
    from wag_gym.grasp import admissible_grasps

    if spec["source"] == "tier":
        return {"task_seed": spec["seed"]}
    draw = seeded_wide_task(spec["seed"])
    k = spec.get("grasp", -1)
    grasps = admissible_grasps(draw.task) if k >= 0 else []
    if k >= len(grasps):
        return None
    return {"task": draw.task, "grasp": draw.grasp if k < 0 else grasps[k]}


def demonstration_unit(spec: dict) -> dict:
    """One task's bound and demonstrations (a sweep unit; JSON in and out).

    Args:
        spec: ``env_id``, ``max_evaluations``, ``source`` (``"tier"``: task ``seed`` of the tier;
            ``"wide"``: draw ``seed`` of the wide family), ``seed`` and optionally ``grasp`` (a
            wide draw's start: -1, the default, its derived grasp; k >= 0 its k-th admissible
            grasp) and ``rehearse`` (the bound keeps only plans PyBullet executes; default
            False).

    Returns:
        The row of :func:`experiments.agent_limits.encoding_bound` with ``demos``: per decision
        the observation (a list), the action and the mask (a string of 0/1). A draw with fewer
        admissible grasps than ``grasp + 1`` gives a row without a plan, 0 evaluations.
    """
    from experiments.agent_limits import encoding_bound

    options = task_options(spec)
    if options is None:
        return {"found": False, "cost": None, "modes": "", "n_evaluations": 0,
                "n_rehearsals": 0, "wall_time": 0.0, "demos": []}  # fmt: skip
    env = model_env(spec["env_id"])
    rehearse = spec.get("rehearse", False)
    row, demos = encoding_bound(env, options, spec["max_evaluations"], rehearse)
    row["demos"] = [
        {"obs": [float(v) for v in o], "action": int(a), "mask": _bits(m)} for o, a, m in demos
    ]
    return row


def demonstration_units(cfg: dict) -> tuple[list, list[int]]:
    """The config's demonstration units (:func:`demonstration_unit`, the tier's train tasks
    first, then each wide draw's starts) and the tier tasks among them."""
    from experiments.clone_agent import demonstration_unit as unit  # by reference (Ray)
    from experiments.sweep import Unit
    from wag_gym.envs.task_family import dexterous_split

    base = {k: cfg[k] for k in ("env_id", "max_evaluations", "rehearse")}
    tier = list(dexterous_split("train"))[: cfg["tier_tasks"]]
    wide = list(range(*cfg["wide_seeds"]))
    units = [Unit(f"tier|{s}", unit, ({**base, "source": "tier", "seed": s},)) for s in tier]
    units += [Unit(f"wide|{s}" + (f"|grasp={k}" if k >= 0 else ""), unit,
                   ({**base, "source": "wide", "seed": s, **({"grasp": k} if k >= 0 else {})},))
              for s in wide for k in cfg["wide_grasps"]]  # fmt: skip
    return units, tier


def taught_demonstrations(clone: dict, store_path: Path, backend, progress: bool = True):
    """The clone config's demonstration rows of the tasks that have a plan, for a study that
    teaches them again (:mod:`experiments.task_features`, :mod:`experiments.dagger`).

    The units of :func:`demonstration_units` are read from the store at ``store_path`` where
    they are stored with the same fingerprint (the clone study's own ``units.jsonl``), else
    computed and added to it.

    Returns:
        ``(taught, report)``: the ``(unit, row)`` pairs with demonstrations, in the units'
        order, and the demonstrations' :class:`~experiments.sweep.SweepReport`.
    """
    from experiments.sweep import UnitStore, run_units_checked

    units, _ = demonstration_units(clone)
    store = UnitStore(store_path).start(True)
    rows, report = run_units_checked(units, backend, store, "demonstrations", progress)
    return [(u, r) for u, r in zip(units, rows) if r["demos"]], report


def check_lookahead(look) -> dict:
    """A study's ``lookahead`` setting, ``{budget: N >= 1, top_k: K >= 1}``.

    Raises:
        UsageError: naming the bad value.
    """
    from wag_gym.evaluation.config import UsageError

    if not (isinstance(look, dict) and set(look) == {"budget", "top_k"} and all(
            isinstance(look[k], int) and not isinstance(look[k], bool) and look[k] >= 1
            for k in look)):  # fmt: skip
        raise UsageError(f"lookahead must be {{budget: N >= 1, top_k: K >= 1}}, got {look!r}")
    return look


def evaluate_clones(members: list, look: dict, tasks: dict, wrap=None) -> dict:
    """Each clone and, of two or more, their ensemble alone on every split of ``tasks``, and
    guiding the lookahead ``look`` (``{budget, top_k}``, the first plan found) on the held-out
    split; ``wrap`` (default none) wraps each agent first (as
    :class:`experiments.task_features.TaskAware` does). Rows of
    :func:`experiments.agent_limits.evaluate_on_tier` per split, by label."""
    from baselines.policies import GuidedPolicy
    from experiments.agent_limits import evaluate_on_tier
    from wag_gym.evaluation.sb3 import AgentEnsemble

    agents = [(m.name, m) for m in members]
    if len(members) > 1:
        agents.append(("ensemble", AgentEnsemble(members)))
    rows = {}
    for label, agent in agents:
        agent = agent if wrap is None else wrap(agent)
        rows[label] = {s: evaluate_on_tier(agent, tasks[s]) for s in tasks}
        guided = GuidedPolicy(agent, max_evaluations=look["budget"], top_k=look["top_k"])
        rows[f"{label} + lookahead {look['budget']} top {look['top_k']}"] = {
            "held_out": evaluate_on_tier(guided, tasks["held_out"])
        }
    return rows


def load_clone_config(path, quick: bool = False) -> dict:
    """The clone study's config at ``path``, loaded and checked (``quick``: its overlay)."""
    from wag_gym.evaluation.config import load_config

    return _check_config(load_config(path, (*CONFIG_KEYS, *OPTIONAL_KEYS), quick))


def _bits(mask) -> str:
    return "".join("1" if b else "0" for b in mask)


def _check_config(cfg: dict) -> dict:
    from wag_gym.evaluation.config import UsageError

    cfg = {**OPTIONAL_KEYS, **cfg}
    missing = [k for k in CONFIG_KEYS if k not in cfg]
    if missing:
        raise UsageError(f"config {cfg['path']!r} lacks {', '.join(missing)}")
    check_wide_seeds(cfg["wide_seeds"])
    for key in ("lookahead", "rehearsed_lookahead"):
        budgets = cfg[key]
        if not isinstance(budgets, list) or any(
            isinstance(b, bool) or not isinstance(b, int) or b < 1 for b in budgets
        ):
            raise UsageError(f"{key} must be a list of integers >= 1, got {budgets!r}")
    grasps = cfg["wide_grasps"]
    if not (
        isinstance(grasps, list)
        and grasps
        and all(isinstance(k, int) and not isinstance(k, bool) and k >= -1 for k in grasps)
        and len(set(grasps)) == len(grasps)
    ):
        raise UsageError(
            f"wide_grasps must be a list of distinct integers >= -1 (-1: the derived grasp, k: "
            f"the k-th admissible grasp), got {grasps!r}"
        )
    for key in ("rehearse", "pybullet"):
        if not isinstance(cfg[key], bool):
            raise UsageError(f"{key} must be true or false, got {cfg[key]!r}")
    planner = cfg["planner"]
    if planner is not None and not (
        isinstance(planner, dict)
        and set(planner) == {"it_max", "seeds"}
        and isinstance(planner["it_max"], int)
        and not isinstance(planner["it_max"], bool)
        and planner["it_max"] >= 1
        and isinstance(planner["seeds"], list)
        and planner["seeds"]
        and all(isinstance(k, int) and not isinstance(k, bool) and k >= 0 for k in planner["seeds"])
    ):
        raise UsageError(
            f"planner must be null or {{it_max: N >= 1, seeds: [k >= 0, ...]}}, got {planner!r}"
        )
    if (cfg["rehearsed_lookahead"] or planner is not None) and not cfg["pybullet"]:
        raise UsageError("rehearsed_lookahead and planner run in PyBullet: set pybullet: true")
    if cfg["ship_seed"] not in cfg["bc_seeds"]:
        raise UsageError(f"ship_seed {cfg['ship_seed']} is not one of bc_seeds {cfg['bc_seeds']}")
    return cfg


def _arrays(rows: list[dict]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    demos = [d for r in rows for d in r["demos"]]
    obs = np.array([d["obs"] for d in demos], dtype=np.float32)
    act = np.array([d["action"] for d in demos], dtype=np.int64)
    msk = np.array([[c == "1" for c in d["mask"]] for d in demos], dtype=bool)
    return obs, act, msk


def _clone(cfg: dict, rows: list[dict], seed: int, epochs: int, env=None, features=None):
    """A fresh MaskablePPO of the agent's config fitted to ``rows``' demonstrations.

    Args:
        cfg: The checked config.
        rows: The demonstration units' rows.
        seed: The model's seed.
        epochs: Full-batch steps of :func:`agents.imitation.behaviour_clone`.
        env: The env the model is built on (default the config's encoded model env); its
            observation space is the demonstrations' observations with ``features``' columns.
        features: Per row, columns appended to each of its observations (None: none).
    """
    from sb3_contrib import MaskablePPO

    from agents.imitation import behaviour_clone

    model = MaskablePPO(
        "MlpPolicy",
        model_env(cfg["env_id"]) if env is None else env,
        seed=seed,
        policy_kwargs={"net_arch": list(cfg["net_arch"])},
        device="cpu",
    )
    obs, act, msk = _arrays(rows)
    if features is not None:
        per_demo = [f for r, f in zip(rows, features) for _ in r["demos"]]
        obs = np.concatenate([obs, np.asarray(per_demo, dtype=np.float32).reshape(len(obs), -1)],
                             axis=1)  # fmt: skip
    losses = behaviour_clone(model, obs, act, msk, epochs=epochs,
                             learning_rate=cfg["bc_learning_rate"])  # fmt: skip
    return model, losses


def save_clone(run_dir: Path, model, cfg: dict, seed: int, imitation: dict) -> None:
    """Save a clone of :func:`_clone` as a run directory in :mod:`agents.train`'s layout
    (``load_agent`` reads it): the agent's resolved config with the clone's network, 0
    timesteps and ``imitation`` (how it was taught)."""
    from agents.config import resolve_config
    from wag_gym.evaluation.sb3 import save_run

    resolved = resolve_config("maskable_ppo", cfg["env_id"])
    save_run(
        run_dir,
        model,
        {
            "algo": "maskable_ppo",
            "env_id": cfg["env_id"],
            "seed": seed,
            **resolved,
            "policy_kwargs": {**resolved.get("policy_kwargs", {}), "net_arch": cfg["net_arch"]},
            "timesteps": 0,
            "imitation": imitation,
        },
    )


def run(cfg: dict, out: Path, runs: Path, command: str, backend=None, resume: bool = False,
        progress: bool = True, ship: bool = False) -> dict:  # fmt: skip
    """Run the three steps with a checked config and write the outputs (module docstring).

    Raises:
        RuntimeError: if a task's unit raised (the others are in ``units.jsonl``).
    """
    import torch

    from agents import PRETRAINED_DIR
    from agents.ship import ship_run
    from baselines.policies import GuidedPolicy, make_policy
    from experiments.agent_limits import SPLITS, evaluate_on_tier
    from experiments.provenance import study_provenance
    from experiments.sweep import Backend, UnitStore, run_units_checked
    from wag_gym.envs.task_family import dexterous_split
    from wag_gym.evaluation.config import display_path
    from wag_gym.evaluation.sb3 import SB3Policy, load_agent

    torch.set_num_threads(1)
    start = time.perf_counter()
    backend = backend or Backend()
    store = UnitStore(out / "units.jsonl").start(resume)
    units, tier = demonstration_units(cfg)
    rows, report = run_units_checked(
        units, backend, store, desc="demonstrations", progress=progress
    )
    tier_rows, wide_rows = rows[: len(tier)], rows[len(tier) :]
    demo_time = time.perf_counter() - start

    t0 = time.perf_counter()
    tasks = {s: list(dexterous_split(s))[: cfg["eval_tasks"]] for s in SPLITS}
    levels = model_env(cfg["env_id"]).get_wrapper_attr("null_levels")
    table, pybullet = {}, {}

    def measure(name: str, policy, lookahead: bool = True) -> None:
        """``policy`` (and, when ``lookahead``, it guiding each budget's search) in the model on
        both splits and, with ``pybullet``, in PyBullet on the held-out split (the rehearsed
        lookahead and the planner in PyBullet only)."""
        variants = [(name, policy, True)]
        if lookahead:
            variants += [(f"{name} + lookahead {b}", GuidedPolicy(policy, max_evaluations=b), True)
                         for b in cfg["lookahead"]]  # fmt: skip
            variants += [(f"{name} + rehearsed lookahead {b}",
                          GuidedPolicy(policy, max_evaluations=b, rehearse=True), False)
                         for b in cfg["rehearsed_lookahead"]]  # fmt: skip
        for label, p, in_model in variants:
            if in_model:
                table[label] = {s: evaluate_on_tier(p, tasks[s]) for s in SPLITS}
            if cfg["pybullet"]:
                pybullet[label] = evaluate_on_tier(p, tasks["held_out"], physics="pybullet")

    measure("fixed-4", make_policy("fixed", n_segments=4), lookahead=False)
    for seed in (cfg["planner"] or {}).get("seeds", []):
        planner = make_policy("planner", it_max=cfg["planner"]["it_max"], seed=seed)
        label = f"planner-{cfg['planner']['it_max']} seed {seed}"
        pybullet[label] = evaluate_on_tier(planner, tasks["held_out"], physics="pybullet")
    measure("shipped agent", load_agent(PRETRAINED_DIR / cfg["env_id"], name="shipped agent"))
    clones = {}
    for seed in cfg["bc_seeds"]:
        model, losses = _clone(cfg, rows, seed, cfg["bc_epochs"])
        name = f"clone seed {seed}"
        measure(name, SB3Policy(model, name=name, null_levels=levels))
        run_dir = runs / f"seed_{seed}"
        save_clone(run_dir, model, cfg, seed, {
            "command": command, "config": display_path(cfg["path"]), "tier_tasks": len(tier),
            "wide_seeds": cfg["wide_seeds"], "wide_grasps": cfg["wide_grasps"],
            "decisions": int(sum(len(r["demos"]) for r in rows)), "epochs": cfg["bc_epochs"],
            "learning_rate": cfg["bc_learning_rate"], "loss_first": losses[0],
            "loss_last": losses[-1]})  # fmt: skip
        clones[seed] = {"run": display_path(run_dir), "loss_first": losses[0],
                        "loss_last": losses[-1]}  # fmt: skip
    scaling = []
    for n in cfg.get("scaling") or []:
        taught = tier_rows + wide_rows[:n]
        held = []
        for seed in cfg["bc_seeds"]:
            model, _ = _clone(cfg, taught, seed, cfg["bc_epochs"])
            policy = SB3Policy(model, name=f"clone {n}", null_levels=levels)
            held.append(evaluate_on_tier(policy, tasks["held_out"])["success"])
        scaling.append({"wide_draws": n, "held_out_success": held})
    scaling.append({"wide_draws": len(wide_rows),
                    "held_out_success": [table[f"clone seed {s}"]["held_out"]["success"]
                                         for s in cfg["bc_seeds"]]})  # fmt: skip
    shipped = display_path(ship_run(runs / f"seed_{cfg['ship_seed']}")) if ship else None
    summary = {
        **study_provenance(command, cfg, (*CONFIG_KEYS, *OPTIONAL_KEYS)),
        "backend": report.backend,
        "resumed": report.resumed,
        "unit_wall_time": report.unit_wall_time,
        "demonstration_wall_time": demo_time,
        "clone_wall_time": time.perf_counter() - t0,
        "wall_time": time.perf_counter() - start,
        "tasks": {"tier_train": len(tier), "tier_train_solved": sum(r["found"] for r in tier_rows),
                  "wide": len(wide_rows), "wide_solved": sum(r["found"] for r in wide_rows)},
        "decisions": int(sum(len(r["demos"]) for r in rows)),
        "rows": table,
        "pybullet_rows": pybullet,
        "versus_planner": versus_planner(pybullet),
        "clones": clones,
        "scaling": scaling,
        "shipped": shipped,
        "bound_per_task": {u.key: {k: v for k, v in r.items() if k != "demos"}
                           for u, r in zip(units, rows)},
    }  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=str) + "\n")
    (out / "table.md").write_text(_table(summary, tasks))
    _plot(summary, len(tasks["held_out"]), out / "scaling.png")
    return summary


def _plot(s: dict, n_held_out: int, path: Path) -> None:
    """Held-out success of the clones against the wide starts taught, with the zero-decision
    plan and the shipped agent as reference lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.6, 3.8))
    for c in s["scaling"]:
        rates = [100 * v / n_held_out for v in c["held_out_success"]]
        ax.scatter([c["wide_draws"]] * len(rates), rates, c="tab:blue", s=16, alpha=0.6)
    xs = [c["wide_draws"] for c in s["scaling"]]
    ax.plot(xs, [100 * np.mean(c["held_out_success"]) / n_held_out for c in s["scaling"]],
            c="tab:blue", marker="o", label="clones (mean over seeds)")  # fmt: skip
    for name, colour in (("fixed-4", "tab:gray"), ("shipped agent", "tab:red")):
        rate = 100 * s["rows"][name]["held_out"]["success"] / n_held_out
        ax.axhline(rate, ls="--", c=colour, label=f"{name} {rate:.0f} %")
    ax.set_xlabel("wide-family starts taught (besides the tier's train split)")
    ax.set_ylabel(f"held-out tier success [%] (of {n_held_out}, model)")
    ax.set_ylim(0, 100)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def versus_planner(rows: dict) -> dict:
    """Each policy's PyBullet figures against the planner's rows (``planner-N seed k``).

    Args:
        rows: The PyBullet rows by label (:func:`~experiments.agent_limits.evaluate_on_tier`'s).

    Returns:
        Per label that is not a planner row: ``pairs``, the (task, planner seed) pairs both
        solve; ``cost`` and ``planner_cost``, the mean executed cost of each over those pairs
        (None without one); ``time_ratio``, the planner's mean decision time over the policy's.
        Empty without planner rows.
    """
    planners = {k: r for k, r in rows.items() if k.startswith("planner-")}
    if not planners:
        return {}
    planner_time = float(np.mean([r["decision_time"] for r in planners.values()]))
    out = {}
    for label, row in rows.items():
        if label in planners:
            continue
        pairs = [
            (row["outcomes"][t][1], p["outcomes"][t][1])
            for p in planners.values()
            for t in row["outcomes"]
            if row["outcomes"][t][0] and p["outcomes"][t][0]
        ]
        out[label] = {
            "pairs": len(pairs),
            "cost": float(np.mean([a for a, _ in pairs])) if pairs else None,
            "planner_cost": float(np.mean([b for _, b in pairs])) if pairs else None,
            "time_ratio": planner_time / max(row["decision_time"], 1e-9),
        }
    return out


def _table(s: dict, tasks: dict) -> str:
    from experiments.agent_limits import FIXED4_LABEL, POLICY_TABLE_HEAD, _cell, policy_table_row
    from experiments.provenance import provenance_line

    t = s["tasks"]
    lines = [
        "# The dexterous tier's agent by imitation",
        "",
        provenance_line(s) + f" (demonstrations {s['demonstration_wall_time']:.0f} s, "
        f"{s['resumed']} of them resumed; {s['unit_wall_time']:.0f} s of unit time; clones and "
        f"evaluation {s['clone_wall_time']:.0f} s). Config `{s['config']}` (SHA-256 "
        f"{s['config_sha256'][:12]}): "
        + ", ".join(f"{k}={v}" for k, v in s["settings"].items())
        + ".",
        "",
        f"Demonstrations: the encoding's bound plans (model physics) of {t['tier_train_solved']} "
        f"of the tier's {t['tier_train']} train tasks and of {t['wide_solved']} of the "
        f"{t['wide']} wide-family starts (draws x wide_grasps; the others have no plan within "
        f"the budget): "
        f"{s['decisions']} decisions. Evaluation in model physics on the tier's train split "
        f"({len(tasks['train'])} tasks) and held-out split ({len(tasks['held_out'])} tasks).",
        "",
        *POLICY_TABLE_HEAD,
    ]
    lines += [policy_table_row(FIXED4_LABEL if k == "fixed-4" else k, r)
              for k, r in s["rows"].items()]  # fmt: skip
    if s.get("pybullet_rows"):
        versus = s.get("versus_planner") or {}
        head = "| policy | held-out success, PyBullet | cost | decision time per task |"
        rule = "|---|---|---|---|"
        against = ""
        if versus:
            head += " cost vs the planner on the pairs both solve | planner's time / policy's |"
            rule += "---|---|"
            against = (
                " Against the planner's rows: the mean executed cost of the policy and of the "
                "planner over the (task, planner seed) pairs both solve, and the planner's mean "
                "decision time over the policy's."
            )
        lines += [
            "",
            f"The held-out split ({len(tasks['held_out'])} tasks) in PyBullet, open loop (the "
            "benchmark's physics): successes, the mean executed cost of the successes and the "
            "mean decision time per task (model lookahead and PyBullet rehearsals included)."
            + against,
            "",
            head,
            rule,
        ]
        for k, r in s["pybullet_rows"].items():
            cost = "-" if r["cost"] is None else f"{r['cost']:.2f}"
            label = FIXED4_LABEL if k == "fixed-4" else k
            line = f"| {label} | {_cell(r)} | {cost} | {1000 * r['decision_time']:.0f} ms |"
            if versus:
                v = versus.get(k)
                if v is None:
                    line += " - | - |"
                else:
                    both = "-"
                    if v["cost"] is not None:
                        both = f"{v['cost']:.2f} vs {v['planner_cost']:.2f} ({v['pairs']} pairs)"
                    line += f" {both} | {v['time_ratio']:.0f}x |"
            lines.append(line)
    lines += [
        "",
        "Behaviour cloning (negative log-likelihood, first -> last step): "
        + ", ".join(
            f"seed {k} {v['loss_first']:.2f} -> {v['loss_last']:.3f}"
            for k, v in s["clones"].items()
        )  # fmt: skip
        + ".",
        "",
        "Held-out success against the wide starts taught (draws x wide_grasps, a draw's starts "
        "together; besides the tier's train split; per clone seed): "
        + "; ".join(
            f"{c['wide_draws']} starts: {', '.join(map(str, c['held_out_success']))}"
            for c in s["scaling"]
        )  # fmt: skip
        + f" (of {len(tasks['held_out'])}).",
        "",
    ]
    if s["shipped"]:
        lines += [f"Shipped: clone seed {s['settings']['ship_seed']} to `{s['shipped']}`.", ""]
    return "\n".join(lines)


@study_main
def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status."""
    from experiments import experiment_parser, study_command
    from experiments.sweep import add_backend_arguments, backend_from_args
    from wag_gym.cli import writable_dir

    parser = experiment_parser("clone_agent", __doc__, DEFAULT_CONFIG, "results/dexterous_clone")
    parser.add_argument("--runs", default="runs/clone_agent", help="the clones' run directories")
    parser.add_argument("--ship", action="store_true",
                        help="ship ship_seed's clone to agents/pretrained/{env_id}")  # fmt: skip
    add_backend_arguments(parser, store="OUT/units.jsonl")
    args = parser.parse_args(argv)
    cfg = load_clone_config(args.config, args.quick)
    out, runs = writable_dir(args.out), writable_dir(args.runs, "--runs")
    command = study_command("clone_agent", args, cfg, DEFAULT_CONFIG)
    s = run(cfg, out, runs, command, backend_from_args(args), args.resume,
            not args.no_progress, args.ship)  # fmt: skip
    best = max(r["held_out"]["success"] for k, r in s["rows"].items() if k.startswith("clone"))
    n = s["rows"]["fixed-4"]["held_out"]["n"]
    print(f"wrote {out}/table.md: clones solve up to {best}/{n} held-out tasks "
          f"({s['wall_time']:.0f} s)")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
