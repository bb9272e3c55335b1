"""What limits the agents on the dexterous tier: the action encoding, the fit, or the tasks.

    python -m experiments.agent_limits [--config experiments/configs/agent_limits.yaml]
        [--out results/agent_limits] [--quick]

The benchmark's agents succeed on fewer held-out tier tasks than the planner. Three measures,
on both splits of the tier and in the model physics (the question is what a policy can learn,
not how PyBullet executes it), tell the candidate causes apart:

1. **The encoding's bound.** :func:`baselines.search.decision_search` restricted to the
   actions of the agent's encoding (``fractions``: its ``K`` switching-time bins; its null
   levels): a task it solves has a plan the agent could emit. If the bound is high, the action
   encoding is not what stops the agent. With ``rehearsed_bound``, the same search on the
   held-out split keeps only plans that also reach the goal when rehearsed in PyBullet
   (:class:`baselines.search.Rehearsal`): the most any policy of this encoding can succeed on
   in the benchmark's PyBullet physics, open loop.
2. **The fit.** The zero-decision plan ``fixed-4`` and the shipped agent on the *train* split:
   an agent that fails training tasks the bound solves has not learned them (exploration,
   optimisation), whatever it would do on new tasks.
3. **Imitation.** A fresh MaskablePPO of the agent's config (same network) fitted by
   behaviour cloning (:func:`agents.imitation.behaviour_clone`) to the bound's plans on the
   train split, per seed: it fits the training tasks by construction; its held-out success is
   what these demonstrations teach about new tasks (generalisation from the tier's train
   split). With ``bc_task_counts``, the same clone is fitted to the plans of only the first
   ``n`` train tasks (in split order) for each ``n``, per seed: held-out success against the
   number of demonstrated tasks says whether more tasks would teach more.

Outputs in ``--out``: ``table.md`` and ``summary.json`` (machine, commit, config, wall times).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time
from pathlib import Path

import numpy as np

from experiments import CONFIG_DIR

__all__ = ["encoding_bound", "encoding_plan", "replay_encoded", "run", "main"]

DEFAULT_CONFIG = CONFIG_DIR / "agent_limits.yaml"
CONFIG_KEYS = (
    "env_id",
    "max_evaluations",
    "tasks_per_split",
    "bc_seeds",
    "bc_epochs",
    "bc_learning_rate",
    "bc_task_counts",
    "rehearsed_bound",
)
SPLITS = ("train", "held_out")


def encoding_bound(env, options: dict, max_evaluations: int, rehearse: bool = False):
    """The encoding's bound on one task and its plan as demonstrations.

    Resets ``env`` (an encoded discrete id, model physics) with ``options`` and returns
    :func:`encoding_plan` from the task's start.

    Args:
        env: The encoded environment (``bins``, ``null_levels``, ``action_masks``).
        options: The reset options naming the task (``{"task_seed": n}``, or ``{"task": ...,
            "grasp": ...}``).
        max_evaluations: The search's budget.
        rehearse: Keep only plans PyBullet also executes (:class:`baselines.search.Rehearsal`);
            the demonstrations are then those plans, recorded in the model as without it.

    Returns:
        ``(row, demos)`` of :func:`encoding_plan`.

    Raises:
        RuntimeError: if the plan does not replay through the encoding to the goal.
    """
    obs, _ = env.reset(options=options)
    try:
        return encoding_plan(env, obs, max_evaluations, rehearse)
    except RuntimeError as exc:
        raise RuntimeError(f"{options}: {exc}") from None


def encoding_plan(env, obs: np.ndarray, max_evaluations: int, rehearse: bool = False):
    """The cheapest plan over the encoding's actions from ``env``'s current state, as
    demonstrations.

    Searches the actions of the encoding (:func:`baselines.search.decision_search` over its
    time bins, longest segment first, and its null levels) on the env's planning copy, then
    replays the plan on ``env`` through the encoding (:func:`replay_encoded`), recording what
    the agent would have seen.

    Args:
        env: The encoded environment in model physics, reset; ``obs`` is its observation.
        obs: The env's current observation.
        max_evaluations: The search's budget.
        rehearse: As :func:`encoding_bound`'s.

    Returns:
        ``(row, demos)``: the search's figures (``found``, ``cost``, ``modes``,
        ``n_evaluations``, ``n_rehearsals``, ``wall_time``) and the list of ``(observation,
        action, mask)`` of the plan's decisions (empty without a plan; ``env`` is then as it was).

    Raises:
        RuntimeError: if the plan does not replay through the encoding to the goal.
    """
    from baselines.search import Rehearsal, decision_search
    from wag_gym.envs.encodings import bin_fractions, encode_discrete
    from wag_gym.evaluation.policy import null_level

    bins, levels = env.get_wrapper_attr("bins"), env.get_wrapper_attr("null_levels")
    fractions = bin_fractions(bins)
    native = env.unwrapped
    with Rehearsal(native) if rehearse else contextlib.nullcontext() as rehearsal:
        plan = decision_search(
            native,
            null_levels=levels,
            max_evaluations=max_evaluations,
            fractions=fractions,
            verify=rehearsal,
        )
    row = {
        "found": plan.found,
        "cost": plan.cost if plan.found else None,
        "modes": " ".join(plan.modes),
        "n_evaluations": plan.n_evaluations,
        "n_rehearsals": rehearsal.n_rehearsals if rehearse else 0,
        "wall_time": plan.wall_time,
    }
    if not plan.found:
        return row, []
    actions = []
    for mode, params in plan.actions:
        level = null_level((mode, params))
        actions.append(encode_discrete(mode, float(params[0]), bins, level, levels))
    demos, info = replay_encoded(env, obs, actions)
    if not info["is_success"]:
        raise RuntimeError(f"the bound's plan does not replay ({info['failure']})")
    return row, demos


def replay_encoded(env, obs: np.ndarray, actions) -> tuple[list, dict]:
    """Step ``env`` (encoded) through ``actions`` from its observation ``obs``, recording
    ``(observation, action, mask)`` before each; returns them and the last step's ``info``."""
    demos, info = [], {}
    for a in actions:
        demos.append((obs.copy(), int(a), env.get_wrapper_attr("action_masks")().copy()))
        obs, _, _, _, info = env.step(a)
    return demos, info


def _bound(env, tasks: list[int], cfg: dict, rehearse: bool = False) -> tuple[dict, list]:
    """:func:`encoding_bound` per tier task: the rows by task and the demonstrations
    ``(obs, action, mask, task seed)``."""
    rows, demos = {}, []
    for seed in tasks:
        rows[seed], d = encoding_bound(env, {"task_seed": seed}, cfg["max_evaluations"], rehearse)
        demos += [(*x, seed) for x in d]
    return rows, demos


def evaluate_on_tier(policy, tasks: list[int], physics: str = "model") -> dict:
    """A policy on tier tasks through the harness: successes, distinct sequences, successes with
    sliding or whole-arm modes, the mean executed cost of the successes, the mean segments its
    search solved and decision time per task [s], and per task its success and executed cost
    (``outcomes``)."""
    from wag_gym.evaluation.harness import evaluate, summarize
    from wag_gym.modes import ContactMode

    records = evaluate(policy, "WholeArmGraspDexterous-v0", tasks, physics=physics)
    summary = summarize(records)
    return {
        "success": summary["n_success"],
        "n": summary["n_episodes"],
        "cost": summary["cost_mean"],
        "segments": float(np.mean([r.n_evaluations or 0 for r in records])),
        "decision_time": summary["wall_time_mean"],
        "sequences": len({" ".join(r.modes) for r in records}),
        "sliding_or_whole_arm": int(
            sum(
                r.success
                and any(ContactMode(m).n_sliding or ContactMode(m).whole_arm for m in r.end_modes)
                for r in records
            )
        ),  # fmt: skip
        "outcomes": {str(r.task_seed): [bool(r.success), float(r.cost)] for r in records},
    }


def run(config: str | Path, out: str | Path, quick: bool = False) -> dict:
    """Run the three measures and write ``table.md`` and ``summary.json`` into ``out``."""
    import gymnasium as gym
    from sb3_contrib import MaskablePPO

    import wag_gym  # noqa: F401 (registers the ids)
    from agents import PRETRAINED_DIR
    from agents.config import resolve_config
    from agents.imitation import behaviour_clone
    from baselines.policies import make_policy
    from experiments.provenance import file_sha256, machine_info, utc_now
    from wag_gym.envs.task_family import dexterous_split
    from wag_gym.evaluation.config import load_config
    from wag_gym.evaluation.sb3 import SB3Policy, load_agent

    start = time.perf_counter()
    cfg = load_config(config, CONFIG_KEYS, quick)
    env = gym.make(cfg["env_id"], physics="model")
    n = cfg.get("tasks_per_split")
    tasks = {s: list(dexterous_split(s))[:n] for s in SPLITS}
    bound, demos = {}, []
    t0 = time.perf_counter()
    for split in SPLITS:
        bound[split], d = _bound(env, tasks[split], cfg)
        if split == "train":
            demos = d
    bound_time = time.perf_counter() - t0
    rehearsed: dict = {}
    if cfg.get("rehearsed_bound"):
        rehearsed, _ = _bound(env, tasks["held_out"], cfg, rehearse=True)
    rehearsed_time = time.perf_counter() - t0 - bound_time
    rows = {
        "bound": {s: {"success": sum(r["found"] for r in bound[s].values()), "n": len(bound[s])}
                  for s in SPLITS},
    }  # fmt: skip
    if rehearsed:
        rows["rehearsed bound"] = {
            "held_out": {"success": sum(r["found"] for r in rehearsed.values()),
                         "n": len(rehearsed)},
        }  # fmt: skip
    rows["fixed-4"] = {
        s: evaluate_on_tier(make_policy("fixed", n_segments=4), tasks[s]) for s in SPLITS
    }
    shipped = load_agent(PRETRAINED_DIR / cfg["env_id"], name="shipped agent")
    rows["shipped agent"] = {s: evaluate_on_tier(shipped, tasks[s]) for s in SPLITS}
    net = resolve_config("maskable_ppo", cfg["env_id"]).get("policy_kwargs", {})
    levels = env.get_wrapper_attr("null_levels")
    bc_info = {}
    counts = [None, *(cfg.get("bc_task_counts") or [])]  # None: every train task
    held_out: dict = {}  # per count: (train tasks taught, each seed's held-out successes)
    for n_tasks in counts:
        taught = tasks["train"] if n_tasks is None else tasks["train"][:n_tasks]
        held_out[n_tasks] = (len(taught), [])
        mine = [d for d in demos if d[3] in taught]
        obs, act, msk = (np.array([d[i] for d in mine]) for i in range(3))
        for seed in cfg["bc_seeds"]:
            name = f"BC seed {seed}" + ("" if n_tasks is None else f", {n_tasks} train tasks")
            model = MaskablePPO("MlpPolicy", env, seed=seed, policy_kwargs=net, device="cpu")
            losses = behaviour_clone(
                model, obs, act, msk, epochs=cfg["bc_epochs"], learning_rate=cfg["bc_learning_rate"]
            )
            policy = SB3Policy(model, name=name, null_levels=levels)
            rows[name] = {s: evaluate_on_tier(policy, tasks[s]) for s in SPLITS}
            held_out[n_tasks][1].append(rows[name]["held_out"]["success"])
            if n_tasks is not None:
                rows[name]["taught"] = {"tasks": len(taught), "decisions": len(mine)}
            else:
                bc_info[seed] = {"loss_first": losses[0], "loss_last": losses[-1]}
    env.close()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    summary = {
        "command": "python -m experiments.agent_limits" + (" --quick" if quick else ""),
        "config": cfg["path"],
        "config_sha256": file_sha256(config),
        "settings": {k: cfg.get(k) for k in CONFIG_KEYS},
        "machine": machine_info(),
        "finished": utc_now(),
        "wall_time": time.perf_counter() - start,
        "bound_wall_time": bound_time,
        "rehearsed_bound_wall_time": rehearsed_time,
        "n_demonstrations": len(demos),
        "rows": rows,
        "bound_per_task": bound,
        "rehearsed_bound_per_task": rehearsed,
        "bc": bc_info,
        # held-out success against the tasks taught, the full split last (with bc_task_counts)
        "bc_scaling": [
            (held_out[n][0], sum(held_out[n][1]) / len(held_out[n][1]), len(tasks["held_out"]))
            for n in [*counts[1:], None]
        ]
        if len(counts) > 1
        else [],
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=str) + "\n")
    (out / "table.md").write_text(_table(summary, tasks))
    return summary


def _cell(entry: dict | None) -> str:
    return "-" if entry is None else f"{entry['success']}/{entry['n']}"


#: The per-policy table of the tier's agent studies (this one and :mod:`experiments.clone_agent`).
POLICY_TABLE_HEAD = [
    "| policy | train success | held-out success | held-out sequences | held-out successes "
    "with sliding or whole-arm modes |",
    "|---|---|---|---|---|",
]
FIXED4_LABEL = "fixed-4 (zero decisions: all-rolling, four equal segments)"


def policy_table_row(label: str, row: dict) -> str:
    """One line of :data:`POLICY_TABLE_HEAD`'s table from a row of :func:`evaluate_on_tier` per
    split."""
    h = row["held_out"]
    seqs, slide = h.get("sequences", ""), h.get("sliding_or_whole_arm", "")
    return f"| {label} | {_cell(row.get('train'))} | {_cell(h)} | {seqs} | {slide} |"


def _table(s: dict, tasks: dict) -> str:
    m = s["machine"]
    lines = [
        "# What limits the agents on the dexterous tier",
        "",
        f"`{s['command']}` at commit {m['commit']}, {s['finished']} UTC, on {m['platform']} "
        f"({m['processor']}, {m['cpus']} CPUs, one process); wall time {s['wall_time']:.0f} s "
        f"(the bound's searches {s['bound_wall_time']:.0f} s, the rehearsed bound's "
        f"{s['rehearsed_bound_wall_time']:.0f} s). Config `{s['config']}` (SHA-256 "
        f"{s['config_sha256'][:12]}): "
        + ", ".join(f"{k}={v}" for k, v in s["settings"].items())
        + ". Model physics (the rehearsed bound: also PyBullet); the tier's train split "
        f"({len(tasks['train'])} tasks) and held-out split ({len(tasks['held_out'])} tasks).",
        "",
        *POLICY_TABLE_HEAD,
    ]
    for name, r in s["rows"].items():
        label = {
            "bound": "bound: exhaustive over the encoding's actions (time bins, null levels)",
            "rehearsed bound": "rehearsed bound: the bound's plans that PyBullet also executes "
            "(held-out split)",
            "fixed-4": FIXED4_LABEL,
        }.get(name, name)
        if "taught" in r:
            label += f" ({r['taught']['decisions']} decisions)"
        lines.append(policy_table_row(label, r))
    lines += [
        "",
        f"Behaviour cloning fits {s['n_demonstrations']} decisions of the bound's train-split "
        "plans with a fresh MaskablePPO of the agent's config (full batch, Adam; negative "
        "log-likelihood per seed: "
        + ", ".join(
            f"seed {k} {v['loss_first']:.2f} -> {v['loss_last']:.3f}" for k, v in s["bc"].items()
        )
        + ").",
        "",
    ]
    curve = s["bc_scaling"]
    if curve:
        lines += [
            "Held-out success of the clones against the number of train tasks they were "
            "taught (mean over the seeds): "
            + ", ".join(f"{n} tasks {m:.1f}/{h}" for n, m, h in curve)
            + ".",
            "",
        ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status."""
    from wag_gym.cli import report

    p = argparse.ArgumentParser(
        prog="python -m experiments.agent_limits", description=__doc__.split("\n")[0]
    )
    p.add_argument("--config", default=str(DEFAULT_CONFIG), help="config (YAML)")
    p.add_argument("--out", default="results/agent_limits", help="output directory")
    p.add_argument("--quick", action="store_true", help="the config's tiny 'quick' overlay")
    args = p.parse_args(argv)
    try:
        s = run(args.config, args.out, args.quick)
    except ValueError as exc:
        return report(exc)
    print(f"wrote {args.out}/table.md ({s['wall_time']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
