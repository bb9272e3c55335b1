"""Do the tier's clones lack the task's parameters? Clones that also observe them.

    python -m experiments.task_features [--config experiments/configs/task_features.yaml]
        [--out results/task_features] [--quick] [--resume] [--ray [--workers N]]

The env's observation (:class:`~wag_gym.envs.WholeArmGraspEnv`) holds the time, the object's
pose and its goal, the joints, the contacts and the mode, but not the task's friction, the
ellipse's semi-axes, the object's mass or the links' radius. The wide family and the tier draw
all of them (:data:`wag_gym.envs.task_family.WIDE_RANGES`), and friction decides which modes the
friction pyramid admits (eq. 4). The clones of :mod:`experiments.clone_agent` fit their
demonstrations less well with more draws (a final negative log-likelihood of 0.03-0.05 on the
tier's train split alone, 0.14-0.16 with 800 draws), as if the cheapest plans of similar
observations disagreed. This study tests that reading:

1. **Demonstrations**: those of ``clone_config``
   (:func:`experiments.clone_agent.demonstration_units`), taken from the store
   ``demonstrations`` (the clone study's ``units.jsonl``; null: ``OUT/demonstrations.jsonl``)
   where they are stored with the same fingerprint, else computed and added to it; and each
   taught task's parameters (one unit per task, stored in ``OUT/units.jsonl``).
2. **Clones per variant**: for each ``variants`` entry (a list of :data:`TASK_FEATURES`
   names; ``[]`` is the clone study's own observation), per seed a fresh MaskablePPO fitted to
   the demonstrations with those parameters appended to every observation, scaled to [0, 1]
   over the wide family's ranges (``clone_agent._clone``), and the seeds' ensemble
   (:class:`~wag_gym.evaluation.sb3.AgentEnsemble`). One unit per variant.
3. **Evaluation**, model physics: each clone and ensemble alone on the tier's train and
   held-out splits, and guiding a search of ``lookahead`` (``{budget, top_k}``,
   :class:`baselines.policies.GuidedPolicy`) on the held-out split. The zero-decision plan
   ``fixed-4`` is the reference row.

An agent observes the parameters through :class:`TaskAware`, which appends them to the
observation from the env's own task: the env is unchanged.

Outputs in ``--out``: ``table.md`` and ``summary.json`` (machine, commit, config, wall times).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

from experiments import CONFIG_DIR, study_main
from wag_gym.envs.task_family import WIDE_RANGES

__all__ = [
    "TASK_FEATURES",
    "task_parameters",
    "task_features",
    "TaskFeatures",
    "TaskAware",
    "run",
    "main",
]

DEFAULT_CONFIG = CONFIG_DIR / "task_features.yaml"
CONFIG_KEYS = ("clone_config", "demonstrations", "variants", "lookahead")

#: The task parameters an agent may observe: the wide family's range of each (its scale to [0, 1]).
TASK_FEATURES = {
    "mu": WIDE_RANGES["mu"],
    "semi_axis_a": WIDE_RANGES["a"],
    "semi_axis_b": WIDE_RANGES["b"],
    "object_mass": WIDE_RANGES["object_mass"],
    "link_radius": WIDE_RANGES["link_radius"],
}


def task_parameters(task) -> dict[str, float]:
    """The :data:`TASK_FEATURES` of a :class:`~wag_gym.task.TaskParams`, unscaled (SI units)."""
    return {
        "mu": task.mu,
        "semi_axis_a": task.semi_axes[0],
        "semi_axis_b": task.semi_axes[1],
        "object_mass": task.object_mass,
        "link_radius": task.link_radius,
    }


def task_features(parameters: dict[str, float], names) -> np.ndarray:
    """The named ones of ``parameters`` (:func:`task_parameters`), each scaled to [0, 1] over
    its range in :data:`TASK_FEATURES` (float32; empty for no names).

    Raises:
        ValueError: naming an unknown parameter.
    """
    unknown = [n for n in names if n not in TASK_FEATURES]
    if unknown:
        raise ValueError(f"unknown task features {unknown}; known: {', '.join(TASK_FEATURES)}")
    return np.array(
        [(parameters[n] - TASK_FEATURES[n][0]) / (TASK_FEATURES[n][1] - TASK_FEATURES[n][0])
         for n in names], dtype=np.float32
    )  # fmt: skip


class TaskFeatures(gym.ObservationWrapper):
    """The env's observation with :func:`task_features` of its current task appended (the
    observation space a clone of a variant is built on)."""

    def __init__(self, env: gym.Env, names) -> None:
        super().__init__(env)
        self.names = list(names)
        task_features(task_parameters(env.unwrapped.task), self.names)  # checks the names
        base = env.observation_space
        n = len(self.names)
        self.observation_space = gym.spaces.Box(
            np.concatenate([base.low, np.full(n, -1.0, np.float32)]),
            np.concatenate([base.high, np.full(n, 2.0, np.float32)]),
            dtype=np.float32,
        )

    def observation(self, observation: np.ndarray) -> np.ndarray:
        features = task_features(task_parameters(self.env.unwrapped.task), self.names)
        return np.concatenate([observation, features])


class TaskAware:
    """A rankable agent (an SB3 policy or an ensemble) that also observes the task's parameters.

    ``act`` and ``action_ranking`` append :func:`task_features` of ``env.task`` to the
    observation and pass it on, so the agent sees what :class:`TaskFeatures` showed it in
    training, in any env of the tier (and in the planning copies a
    :class:`~baselines.policies.GuidedPolicy` searches).

    Args:
        agent: The agent, with ``action_ranking(obs, env)`` and ``act(obs, env)``.
        names: The :data:`TASK_FEATURES` it observes, in its training order.
    """

    rankable = True

    def __init__(self, agent, names) -> None:
        self.agent, self.names = agent, list(names)
        self.name = getattr(agent, "name", "agent")
        self.n_evaluations = None
        self.planned_cost = None

    def _observed(self, obs: np.ndarray, env) -> np.ndarray:
        task = getattr(env, "unwrapped", env).task
        features = task_features(task_parameters(task), self.names)
        return np.concatenate([np.asarray(obs, np.float32), features])

    def reset(self, env) -> None:
        self.agent.reset(env)

    def action_ranking(self, obs: np.ndarray, env) -> list:
        return self.agent.action_ranking(self._observed(obs, env), env)

    def act(self, obs: np.ndarray, env):
        return self.agent.act(self._observed(obs, env), env)


def task_parameter_unit(spec: dict) -> dict:
    """A taught task's parameters (a sweep unit: ``source`` ``"tier"`` or ``"wide"``, ``seed``)."""
    from wag_gym.envs.task_family import dexterous_task, seeded_wide_task

    task = dexterous_task(spec["seed"])[0] if spec["source"] == "tier" else (
        seeded_wide_task(spec["seed"]).task)  # fmt: skip
    return task_parameters(task)


def variant_unit(spec: dict) -> dict:
    """One variant's clones and their ensemble, fitted and evaluated (a sweep unit).

    Args:
        spec: ``clone`` (the clone study's checked config), ``names`` (the observed
            parameters), ``rows`` (the demonstration rows), ``parameters`` (each row's task
            parameters) and ``lookahead`` (``{budget, top_k}``).

    Returns:
        ``{label: {split: evaluate_on_tier row}}`` and the fits' ``losses`` per seed.
    """
    import torch

    from experiments.clone_agent import _clone, evaluate_clones, model_env
    from wag_gym.envs.task_family import dexterous_split
    from wag_gym.evaluation.sb3 import SB3Policy

    torch.set_num_threads(1)
    cfg, names, look = spec["clone"], spec["names"], spec["lookahead"]
    base = model_env(cfg["env_id"])
    env = TaskFeatures(base, names)
    features = [task_features(p, names) for p in spec["parameters"]]
    levels = base.get_wrapper_attr("null_levels")
    tasks = {s: list(dexterous_split(s))[: cfg["eval_tasks"]] for s in ("train", "held_out")}
    members, losses = [], {}
    for seed in cfg["bc_seeds"]:
        model, fit = _clone(cfg, spec["rows"], seed, cfg["bc_epochs"], env, features)
        members.append(SB3Policy(model, name=f"clone seed {seed}", null_levels=levels))
        losses[str(seed)] = [fit[0], fit[-1]]
    rows = evaluate_clones(members, look, tasks, wrap=lambda agent: TaskAware(agent, names))
    return {"rows": rows, "losses": losses}


def _check_config(cfg: dict) -> dict:
    from experiments.clone_agent import check_lookahead
    from wag_gym.evaluation.config import UsageError

    variants = cfg["variants"]
    if not (
        isinstance(variants, dict)
        and variants
        and all(
            isinstance(v, list) and all(n in TASK_FEATURES for n in v) for v in variants.values()
        )
    ):
        raise UsageError(
            f"variants must map names to lists of task features ({', '.join(TASK_FEATURES)}), "
            f"got {variants!r}"
        )  # fmt: skip
    check_lookahead(cfg["lookahead"])
    return cfg


def run(cfg: dict, clone: dict, out: Path, command: str, backend=None, resume: bool = False,
        progress: bool = True) -> dict:  # fmt: skip
    """The three steps (module docstring) with checked configs; writes the outputs.

    Raises:
        RuntimeError: if a unit raised (the others are stored).
    """
    from baselines.policies import make_policy
    from experiments.agent_limits import SPLITS, evaluate_on_tier
    from experiments.clone_agent import taught_demonstrations
    from experiments.provenance import file_sha256, study_provenance
    from experiments.sweep import Backend, Unit, UnitStore, run_units_checked
    from experiments.task_features import task_parameter_unit, variant_unit  # by reference
    from wag_gym.envs.task_family import dexterous_split
    from wag_gym.evaluation.config import display_path

    start = time.perf_counter()
    backend = backend or Backend()
    demo_path = cfg["demonstrations"] or out / "demonstrations.jsonl"
    taught, demo_report = taught_demonstrations(clone, demo_path, backend, progress)
    store = UnitStore(out / "units.jsonl").start(resume)
    tasks = sorted({u.args[0]["source"] + "|" + str(u.args[0]["seed"]) for u, _ in taught})
    parameter_units = [Unit(f"task|{k}", task_parameter_unit,
                            ({"source": k.split("|")[0], "seed": int(k.split("|")[1])},))
                       for k in tasks]  # fmt: skip
    found, own = run_units_checked(parameter_units, backend, store, "task parameters", progress)
    by_task = dict(zip(tasks, found))
    parameters = [by_task[f"{u.args[0]['source']}|{u.args[0]['seed']}"] for u, _ in taught]
    variant_units = [
        Unit(f"variant|{name}", variant_unit, ({
            "clone": {k: clone[k] for k in ("env_id", "eval_tasks", "bc_seeds", "bc_epochs",
                                             "bc_learning_rate", "net_arch")},
            "names": names, "rows": [r for _, r in taught], "parameters": parameters,
            "lookahead": cfg["lookahead"]},))
        for name, names in cfg["variants"].items()
    ]  # fmt: skip
    results, report = run_units_checked(variant_units, backend, store, "variants", progress)
    fixed = make_policy("fixed", n_segments=4)
    split_tasks = {s: list(dexterous_split(s))[: clone["eval_tasks"]] for s in SPLITS}
    reference = {s: evaluate_on_tier(fixed, split_tasks[s]) for s in SPLITS}
    summary = {
        **study_provenance(command, cfg, CONFIG_KEYS),
        "clone_config": display_path(clone["path"]),
        "clone_config_sha256": file_sha256(clone["path"]),
        "backend": report.backend,
        "demonstrations_resumed": demo_report.resumed,
        "unit_wall_time": own.unit_wall_time + report.unit_wall_time,
        "demonstration_unit_wall_time": demo_report.unit_wall_time,
        "wall_time": time.perf_counter() - start,
        "taught_tasks": len(taught),
        "decisions": int(sum(len(r["demos"]) for _, r in taught)),
        "fixed-4": reference,
        "variants": {name: res for name, res in zip(cfg["variants"], results)},
    }
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=str) + "\n")
    (out / "table.md").write_text(_table(summary, split_tasks))
    return summary


def _table(s: dict, tasks: dict) -> str:
    from experiments.agent_limits import FIXED4_LABEL, POLICY_TABLE_HEAD, policy_table_row
    from experiments.provenance import provenance_line

    lines = [
        "# Clones that also observe the task's parameters",
        "",
        provenance_line(s) + f" ({s['unit_wall_time']:.0f} s of unit time for the task "
        f"parameters and the variants, as stored; {s['demonstrations_resumed']} demonstration "
        f"units resumed, {s['demonstration_unit_wall_time']:.0f} s of unit time as stored). "
        f"Config `{s['config']}` "
        f"(SHA-256 {s['config_sha256'][:12]}), demonstrations of `{s['clone_config']}` "
        f"(SHA-256 {s['clone_config_sha256'][:12]}): {s['decisions']} decisions on "
        f"{s['taught_tasks']} taught tasks. Model physics; the tier's train split "
        f"({len(tasks['train'])} tasks) and held-out split ({len(tasks['held_out'])} tasks).",
        "",
        *POLICY_TABLE_HEAD,
        policy_table_row(FIXED4_LABEL, s["fixed-4"]),
    ]
    for name, res in s["variants"].items():
        observed = ", ".join(s["settings"]["variants"][name]) or "the env's observation only"
        for label, row in res["rows"].items():
            lines.append(policy_table_row(f"{label} [{name}: {observed}]", row))
    lines += [
        "",
        "Segments the lookahead solved per held-out task (mean): "
        + "; ".join(
            f"{name} "
            + ", ".join(
                f"{row['held_out']['segments']:.1f}"
                for label, row in res["rows"].items()
                if "lookahead" in label
            )
            for name, res in s["variants"].items()
        )
        + " (the clones' seeds, then the ensemble).",
    ]
    lines += ["", "Behaviour cloning, final negative log-likelihood per seed: " + "; ".join(
        f"{name} " + ", ".join(f"{v[1]:.3f}" for v in res["losses"].values())
        for name, res in s["variants"].items()) + ".", ""]  # fmt: skip
    return "\n".join(lines)


@study_main
def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status."""
    from experiments import experiment_parser, study_command
    from experiments.clone_agent import load_clone_config
    from experiments.sweep import add_backend_arguments, backend_from_args
    from wag_gym.cli import writable_dir
    from wag_gym.evaluation.config import load_config

    parser = experiment_parser("task_features", __doc__, DEFAULT_CONFIG, "results/task_features")
    add_backend_arguments(parser, store="OUT/units.jsonl")
    args = parser.parse_args(argv)
    cfg = _check_config(load_config(args.config, CONFIG_KEYS, args.quick))
    clone = load_clone_config(cfg["clone_config"], args.quick)
    out = writable_dir(args.out)
    command = study_command("task_features", args, cfg, DEFAULT_CONFIG)
    s = run(cfg, clone, out, command, backend_from_args(args), args.resume,
            not args.no_progress)  # fmt: skip
    print(f"wrote {out}/table.md ({s['wall_time']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
