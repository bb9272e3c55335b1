"""Do the tier's clones fail where their own earlier decisions took them? Dataset aggregation.

    python -m experiments.dagger [--config experiments/configs/dagger.yaml]
        [--out results/dagger] [--runs runs/dagger] [--quick] [--resume] [--ray [--workers N]]

The clones of :mod:`experiments.clone_agent` learn the encoding's bound plans from the states
of those plans only. Where a clone's decision differs from the bound's, its next state is one
no demonstration showed, and a small error can compound into a failed plan. DAgger (dataset
aggregation; Ross, Gordon and Bagnell, AISTATS 2011) is the standard remedy: roll the learner
out, label the states *it* visits with the expert, and fit again on everything. This study runs
it with the clone study's own expert and seeds:

1. **Demonstrations**: those of ``clone_config``
   (:func:`experiments.clone_agent.demonstration_units`), from the store ``demonstrations``
   where they are stored with the same fingerprint, else computed and added to it.
2. **Round 0**: per seed of the clone config a fresh clone fitted to them
   (``clone_agent._clone``: the clone study's fits again, by the same code), saved as
   ``RUNS/round_0/seed_{k}``, and the seeds' ensemble
   (:class:`~wag_gym.evaluation.sb3.AgentEnsemble`).
3. **Rounds 1 .. rounds**: the previous round's ensemble is rolled out deterministically, in
   model physics, on each taught task whose bound plan it does not reproduce (a deterministic
   policy that takes the bound's action at each of the bound's states visits only those
   states, which are labelled already). At each state the rollout reaches off the bound's
   path, the expert (:func:`experiments.agent_limits.encoding_plan`: the same bound, with the
   clone config's ``max_evaluations``) plans from there, and its plan's decisions (that
   state's label and the plan's continuation) become demonstrations. A rollout stops at the
   episode's end or at a state from which the expert finds no plan; a state labelled in an
   earlier round is not searched again. One sweep unit per task and round
   (:mod:`experiments.sweep`, stored in ``OUT/units.jsonl``). Then fresh clones of every seed
   on the demonstrations and all labels so far, saved as ``RUNS/round_{r}/seed_{k}``.
4. **Evaluation** per round, model physics: each clone and the ensemble alone on the tier's
   train and held-out splits, and guiding a search of ``lookahead`` (``{budget, top_k}``,
   :class:`baselines.policies.GuidedPolicy`) on the held-out split; the zero-decision plan
   ``fixed-4`` is the reference row. The held-out tasks are never rolled out or labelled.

Outputs in ``--out``: ``table.md`` and ``summary.json`` (machine, commit, config, wall times).
"""

from __future__ import annotations

import functools
import hashlib
import json
import sys
import time
from pathlib import Path

import numpy as np

from experiments import CONFIG_DIR, study_main

__all__ = ["rollout_unit", "reproduces", "run", "main"]

DEFAULT_CONFIG = CONFIG_DIR / "dagger.yaml"
CONFIG_KEYS = ("clone_config", "demonstrations", "rounds", "lookahead")


def _load_agent(paths: list[str]):
    """The agent of run directories: one run, or the ensemble of several."""
    from wag_gym.evaluation.sb3 import load_agent, load_ensemble

    return load_agent(paths[0]) if len(paths) == 1 else load_ensemble(paths)


def _choice(agent, obs: np.ndarray, masks: np.ndarray) -> int:
    """The agent's deterministic action (its most probable allowed one, as the discrete
    encoding's index) at ``obs`` under the encoded env's ``masks``."""
    return int(np.argmax(agent.action_probs(np.asarray(obs, dtype=np.float32), masks)))


def reproduces(agent, demos: list[dict]) -> bool:
    """Whether ``agent`` takes the demonstrated action at every demonstrated state of one plan
    (``demos`` as the clone study stores them): then its deterministic rollout from the plan's
    start is the plan."""
    return all(
        _choice(agent, np.array(d["obs"]), np.array([c == "1" for c in d["mask"]])) == d["action"]
        for d in demos
    )


@functools.lru_cache(maxsize=2)
def _label_env(env_id: str):
    """A second encoded model env of ``env_id`` (one per id and process, beside
    :func:`experiments.clone_agent.model_env`), on which the expert plans and its plans are
    replayed, so that the rollout's own env is never stepped by them."""
    import gymnasium as gym

    return gym.make(env_id, physics="model")


def rollout_unit(spec: dict) -> dict:
    """One taught task's rollout of the learner and the expert's labels (a sweep unit).

    Args:
        spec: ``env_id``, ``max_evaluations`` (the expert's budget), ``task`` (a
            demonstration unit's ``source``, ``seed`` and optional ``grasp``), ``agents``
            (the learner's run directories: one, or an ensemble), ``agents_sha256`` (their
            models' digests, so that a stored unit of other models is not resumed),
            ``teacher`` (the bound's actions on the task, in order) and ``labelled`` (``[prefix,
            found]`` of the states searched in earlier rounds: not searched again, and the
            rollout ends at one from which the expert found no plan).

    Returns:
        ``steps`` (the learner's decisions), ``success`` (whether its rollout reached the
        goal), ``end`` (``"episode"`` or ``"no plan"``) and ``labels``: per state searched off
        the bound's path, its action ``prefix``, whether the expert ``found`` a plan, its
        ``n_evaluations``, ``wall_time`` and ``demos`` (as the clone study stores them).
    """
    import torch

    from experiments.agent_limits import encoding_plan
    from experiments.clone_agent import _bits, model_env, task_options

    torch.set_num_threads(1)
    agent = _load_agent(spec["agents"])
    env, label_env = model_env(spec["env_id"]), _label_env(spec["env_id"])
    options = task_options(spec["task"])
    teacher = list(spec["teacher"])
    labelled = {tuple(prefix): found for prefix, found in spec["labelled"]}
    obs, _ = env.reset(options=options)
    taken: list[int] = []
    labels: list[dict] = []
    info: dict = {}
    end = "episode"
    while True:
        masks = env.get_wrapper_attr("action_masks")()
        if labelled.get(tuple(taken)) is False:
            end = "no plan"
            break
        if taken != teacher[: len(taken)] and tuple(taken) not in labelled:
            state, _ = label_env.reset(options=options)
            for a in taken:
                state, *_ = label_env.step(a)
            row, demos = encoding_plan(label_env, state, spec["max_evaluations"])
            labels.append({
                "prefix": list(taken), "found": row["found"],
                "n_evaluations": row["n_evaluations"], "wall_time": row["wall_time"],
                "demos": [{"obs": [float(v) for v in o], "action": int(a), "mask": _bits(m)}
                          for o, a, m in demos],
            })  # fmt: skip
            if not row["found"]:
                end = "no plan"
                break
        a = _choice(agent, obs, masks)
        obs, _, terminated, truncated, info = env.step(a)
        taken.append(a)
        if terminated or truncated:
            break
    return {
        "steps": len(taken),
        "success": bool(info.get("is_success", False)),
        "end": end,
        "labels": labels,
    }


def _digest(run_dir: Path) -> str:
    return hashlib.sha256((run_dir / "model.zip").read_bytes()).hexdigest()


def _check_config(cfg: dict) -> dict:
    from experiments.clone_agent import check_lookahead
    from wag_gym.evaluation.config import UsageError

    rounds = cfg["rounds"]
    if isinstance(rounds, bool) or not isinstance(rounds, int) or rounds < 0:
        raise UsageError(f"rounds must be an integer >= 0, got {rounds!r}")
    check_lookahead(cfg["lookahead"])
    return cfg


def run(cfg: dict, clone: dict, out: Path, runs: Path, command: str, backend=None,
        resume: bool = False, progress: bool = True) -> dict:  # fmt: skip
    """The four steps (module docstring) with checked configs; writes the outputs.

    Raises:
        RuntimeError: if a unit raised (the others are stored).
    """
    import torch

    from baselines.policies import make_policy
    from experiments.agent_limits import SPLITS, evaluate_on_tier
    from experiments.clone_agent import (
        _clone,
        evaluate_clones,
        model_env,
        save_clone,
        taught_demonstrations,
    )
    from experiments.dagger import rollout_unit  # by reference (Ray)
    from experiments.provenance import file_sha256, study_provenance
    from experiments.sweep import Backend, Unit, UnitStore, run_units_checked
    from wag_gym.envs.task_family import dexterous_split
    from wag_gym.evaluation.config import display_path
    from wag_gym.evaluation.sb3 import AgentEnsemble, SB3Policy

    torch.set_num_threads(1)
    start = time.perf_counter()
    backend = backend or Backend()
    demo_path = cfg["demonstrations"] or out / "demonstrations.jsonl"
    taught, demo_report = taught_demonstrations(clone, demo_path, backend, progress)
    store = UnitStore(out / "units.jsonl").start(resume)
    levels = model_env(clone["env_id"]).get_wrapper_attr("null_levels")
    tasks = {s: list(dexterous_split(s))[: clone["eval_tasks"]] for s in SPLITS}
    fixed = make_policy("fixed", n_segments=4)
    reference = {s: evaluate_on_tier(fixed, tasks[s]) for s in SPLITS}
    labelled: dict[str, list[dict]] = {u.key: [] for u, _ in taught}  # per task, every round's
    rounds, unit_time = [], 0.0
    for r in range(cfg["rounds"] + 1):
        t0 = time.perf_counter()
        extra = [lab for labs in labelled.values() for lab in labs if lab["demos"]]
        members, losses, dirs = [], {}, []
        for seed in clone["bc_seeds"]:
            model, fit = _clone(clone, [row for _, row in taught] + extra, seed,
                                clone["bc_epochs"])  # fmt: skip
            run_dir = runs / f"round_{r}" / f"seed_{seed}"
            save_clone(run_dir, model, clone, seed, {
                "command": command, "config": display_path(cfg["path"]), "round": r,
                "decisions": int(sum(len(row["demos"]) for _, row in taught)),
                "labelled_decisions": int(sum(len(lab["demos"]) for lab in extra)),
                "epochs": clone["bc_epochs"], "learning_rate": clone["bc_learning_rate"],
                "loss_first": fit[0], "loss_last": fit[-1]})  # fmt: skip
            members.append(SB3Policy(model, name=f"clone seed {seed}", null_levels=levels))
            losses[str(seed)] = [fit[0], fit[-1]]
            dirs.append(run_dir)
        learner = AgentEnsemble(members) if len(members) > 1 else members[0]
        deviating = [(u, row) for u, row in taught if not reproduces(learner, row["demos"])]
        entry = {
            "round": r,
            "labelled_states": len(extra),
            "labelled_decisions": int(sum(len(lab["demos"]) for lab in extra)),
            "losses": losses,
            "reproduced": len(taught) - len(deviating),
            "runs": [display_path(d) for d in dirs],
            "rows": evaluate_clones(members, cfg["lookahead"], tasks),
        }
        if r < cfg["rounds"]:
            sha = [_digest(d) for d in dirs]
            rollout_units = [Unit(f"rollout|{r}|{u.key}", rollout_unit, ({
                "env_id": clone["env_id"], "max_evaluations": clone["max_evaluations"],
                "task": {k: u.args[0][k] for k in ("source", "seed", "grasp") if k in u.args[0]},
                "agents": [str(d.resolve()) for d in dirs], "agents_sha256": sha,
                "teacher": [d["action"] for d in row["demos"]],
                "labelled": [[lab["prefix"], lab["found"]] for lab in labelled[u.key]]},))
                for u, row in deviating]  # fmt: skip
            found, report = run_units_checked(rollout_units, backend, store, f"round {r + 1}",
                                              progress)  # fmt: skip
            unit_time += report.unit_wall_time
            for (u, _), res in zip(deviating, found):
                labelled[u.key] += res["labels"]
            entry["rollouts"] = {
                "tasks": len(deviating),
                "success": sum(res["success"] for res in found),
                "no_plan": sum(res["end"] == "no plan" for res in found),
                "searched": sum(len(res["labels"]) for res in found),
                "unit_wall_time": report.unit_wall_time,
            }
        entry["wall_time"] = time.perf_counter() - t0
        rounds.append(entry)
    summary = {
        **study_provenance(command, cfg, CONFIG_KEYS),
        "clone_config": display_path(clone["path"]),
        "clone_config_sha256": file_sha256(clone["path"]),
        "backend": demo_report.backend,
        "demonstrations_resumed": demo_report.resumed,
        "demonstration_unit_wall_time": demo_report.unit_wall_time,
        "unit_wall_time": unit_time,
        "wall_time": time.perf_counter() - start,
        "taught_tasks": len(taught),
        "decisions": int(sum(len(row["demos"]) for _, row in taught)),
        "fixed-4": reference,
        "rounds": rounds,
    }
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=str) + "\n")
    (out / "table.md").write_text(_table(summary, tasks))
    return summary


def _table(s: dict, tasks: dict) -> str:
    from experiments.agent_limits import FIXED4_LABEL, POLICY_TABLE_HEAD, policy_table_row
    from experiments.provenance import provenance_line

    lines = [
        "# Dataset aggregation: the clones taught the states their own plans reach",
        "",
        provenance_line(s) + f" ({s['unit_wall_time']:.0f} s of unit time for the rollouts, as "
        f"stored; {s['demonstrations_resumed']} demonstration units resumed, "
        f"{s['demonstration_unit_wall_time']:.0f} s of unit time as stored). Config "
        f"`{s['config']}` (SHA-256 {s['config_sha256'][:12]}), demonstrations of "
        f"`{s['clone_config']}` (SHA-256 {s['clone_config_sha256'][:12]}): {s['decisions']} "
        f"decisions on {s['taught_tasks']} taught tasks. Model physics; the tier's train split "
        f"({len(tasks['train'])} tasks) and held-out split ({len(tasks['held_out'])} tasks).",
        "",
        "| round | states labelled so far (decisions) | taught plans the ensemble reproduces | "
        "rollouts off them: reached the goal, ended without an expert plan, states searched | "
        "final loss per seed |",
        "|---|---|---|---|---|",
    ]
    for e in s["rounds"]:
        ro = e.get("rollouts")
        rollouts = (f"{ro['tasks']}: {ro['success']}, {ro['no_plan']}, {ro['searched']}"
                    if ro else "-")  # fmt: skip
        lines.append(
            f"| {e['round']} | {e['labelled_states']} ({e['labelled_decisions']}) | "
            f"{e['reproduced']}/{s['taught_tasks']} | {rollouts} | "
            + ", ".join(f"{v[1]:.3f}" for v in e["losses"].values())
            + " |"
        )
    lines += ["", *POLICY_TABLE_HEAD, policy_table_row(FIXED4_LABEL, s["fixed-4"])]
    for e in s["rounds"]:
        for label, row in e["rows"].items():
            lines.append(policy_table_row(f"round {e['round']}: {label}", row))
    lines += ["", "Segments the lookahead solved per held-out task (mean): " + "; ".join(
        f"round {e['round']} " + ", ".join(f"{row['held_out']['segments']:.1f}"
                                           for label, row in e["rows"].items()
                                           if "lookahead" in label)
        for e in s["rounds"]) + " (the clones' seeds, then the ensemble).", ""]  # fmt: skip
    return "\n".join(lines)


@study_main
def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status."""
    from experiments import experiment_parser, study_command
    from experiments.clone_agent import load_clone_config
    from experiments.sweep import add_backend_arguments, backend_from_args
    from wag_gym.cli import writable_dir
    from wag_gym.evaluation.config import load_config

    parser = experiment_parser("dagger", __doc__, DEFAULT_CONFIG, "results/dagger")
    parser.add_argument("--runs", default="runs/dagger", help="the rounds' run directories")
    add_backend_arguments(parser, store="OUT/units.jsonl")
    args = parser.parse_args(argv)
    cfg = _check_config(load_config(args.config, CONFIG_KEYS, args.quick))
    clone = load_clone_config(cfg["clone_config"], args.quick)
    out, runs = writable_dir(args.out), writable_dir(args.runs, "--runs")
    command = study_command("dagger", args, cfg, DEFAULT_CONFIG)
    s = run(cfg, clone, out, runs, command, backend_from_args(args), args.resume,
            not args.no_progress)  # fmt: skip
    print(f"wrote {out}/table.md ({s['wall_time']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
