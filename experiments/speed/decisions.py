"""Decision time per task on the dexterous tier: the planner against the agents, on one core.

    python -m experiments.speed.decisions [--tasks N] [--planner-seeds 0 1 2] [--it-max 10]
        [--lookahead 20 200] [--beam 20:2 200:5] [--bound 60:3 60:3:10] [--agent DIR ...]
        [--ensemble DIR,DIR,... ...] [--critic DIR] [--json FILE]

Issue 14's target: the best agent decides at least 100 times faster per task than the paper's
planner at ``it_max = 10``. Both plan on the model (the agents' lookahead searches it; the
planner plans on it at reset), so the decision time is the same with either physics, and this
script runs the tier's held-out tasks (the first ``--tasks``, all 28 by default) with
``physics="model"``, pinned to one core, nothing else timed. Per policy it prints the mean
decision time per task (the harness's ``policy.reset`` + ``policy.act`` wall time), the
planner's mean over it, and the segments the policy solved per task (its inverse-problem
solves, ``n_evaluations``: where the time goes, since both search the same model). The
policies: ``planner-{it_max}`` per seed, and per agent (the shipped
``WholeArmGraspDexterousDiscrete-v0`` agent and every ``--agent`` run directory) the agent alone
and with each ``--lookahead`` budget (:class:`baselines.policies.GuidedPolicy`), with each
``--beam BUDGET:K`` (the lookahead over the agent's ``K`` most probable actions, ``top_k``) and
with each ``--bound BUDGET:K`` (the same beam searched for the cheapest plan within the budget,
``first_found=False``: branch and bound; ``BUDGET:K:E`` stops it ``E`` segments after its first
plan, ``improve``). ``--beam 10:1`` solves the agent's own plan once in the model and nothing
else: the least time any lookahead takes, so its ratio bounds theirs. Each ``--ensemble`` is one
more agent: the runs it lists, comma-separated, as an
:class:`~wag_gym.evaluation.sb3.AgentEnsemble`. With ``--critic``, every agent is also timed
behind that critic (:class:`agents.critic.CriticFilter`, ``experiments.segment_critic``), with
the same searches.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from experiments.speed.planner import pin_to_one_core

__all__ = ["TARGET_RATIO", "run", "main"]

TARGET_RATIO = 100.0


def _mean_decision_time(policy, tasks: list[int]) -> tuple[float, int, float]:
    """Mean decision time per task [s], successes and mean segments solved per task (the
    policy's inverse-problem solves; 0 for a policy that solves none), model physics."""
    from wag_gym.evaluation.harness import evaluate

    records = evaluate(policy, "WholeArmGraspDexterous-v0", tasks, physics="model")
    segments = float(np.mean([r.n_evaluations or 0 for r in records]))
    return (
        float(np.mean([r.decision_time for r in records])),
        sum(r.success for r in records),
        segments,
    )


def run(
    n_tasks: int | None = None,
    planner_seeds: tuple[int, ...] = (0, 1, 2),
    it_max: int = 10,
    lookahead: tuple[int, ...] = (20, 200),
    agents: tuple[str, ...] = (),
    beams: tuple[tuple[int, int], ...] = (),
    bounds: tuple[tuple[int, ...], ...] = (),
    ensembles: tuple[tuple[str, ...], ...] = (),
    critic: str | None = None,
) -> dict:
    """Time every policy on the held-out tier tasks; returns ``{label: {time, success}}`` and the
    planner's mean time over each policy's (``ratio``)."""
    from agents import PRETRAINED_DIR
    from baselines.policies import GuidedPolicy, make_policy
    from wag_gym.envs.task_family import dexterous_split
    from wag_gym.evaluation.sb3 import load_agent, load_ensemble

    tasks = list(dexterous_split("held_out"))[:n_tasks]
    rows: dict[str, dict] = {}

    def measure(label: str, policy) -> None:
        seconds, success, segments = _mean_decision_time(policy, tasks)
        rows[label] = {"time": seconds, "success": success, "segments": segments}
        print(f"{label:40s} {1e3 * seconds:9.1f} ms per task, {success}/{len(tasks)} in the model,"
              f" {segments:.1f} segments solved", flush=True)  # fmt: skip

    measure("warm-up (fixed-4)", make_policy("fixed", n_segments=4))  # numba caches, first env
    for seed in planner_seeds:
        measure(f"planner-{it_max} seed {seed}", make_policy("planner", it_max=it_max, seed=seed))
    runs = [("shipped agent", PRETRAINED_DIR / "WholeArmGraspDexterousDiscrete-v0")]
    runs += [(str(path), Path(path)) for path in agents]
    loaded = [(name, load_agent(path, name=name)) for name, path in runs]
    for members in ensembles:
        name = f"ensemble ({', '.join(members)})"
        loaded.append((name, load_ensemble(members, name=name)))
    if critic is not None:
        from agents.critic import CriticFilter, load_critic

        rater = load_critic(critic)
        loaded += [(f"{name} + critic", CriticFilter(agent, rater, name=f"{name} + critic"))
                   for name, agent in loaded]  # fmt: skip
    for name, agent in loaded:
        measure(name, agent)
        for budget in lookahead:
            measure(f"{name} + lookahead {budget}", GuidedPolicy(agent, max_evaluations=budget))
        for budget, k in beams:
            beam = GuidedPolicy(agent, max_evaluations=budget, top_k=k)
            measure(f"{name} + lookahead {budget} (top {k})", beam)
        for budget, k, *improve in bounds:
            bound = GuidedPolicy(agent, max_evaluations=budget, top_k=k, first_found=False,
                                 improve=improve[0] if improve else None)  # fmt: skip
            more = f", improving {improve[0]}" if improve else ""
            measure(f"{name} + branch and bound {budget} (top {k}{more})", bound)
    planner = float(np.mean([rows[f"planner-{it_max} seed {s}"]["time"] for s in planner_seeds]))
    for row in rows.values():
        row["ratio"] = planner / max(row["time"], 1e-9)
    return {"tasks": tasks, "planner_time": planner, "rows": rows}


def main(argv: list[str] | None = None) -> int:
    """Command line; prints the ratios and whether each agent row meets the 100x target."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=None, help="the first N held-out tasks")
    parser.add_argument("--planner-seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--it-max", type=int, default=10)
    parser.add_argument("--lookahead", type=int, nargs="*", default=[20, 200])
    parser.add_argument("--beam", nargs="*", default=[], metavar="BUDGET:K",
                        help="a lookahead over the agent's K most probable actions")  # fmt: skip
    parser.add_argument("--bound", nargs="*", default=[], metavar="BUDGET:K[:E]",
                        help="the beam searched for the cheapest plan in the budget (E: at most "
                             "E segments after the first plan)")  # fmt: skip
    parser.add_argument("--agent", action="append", default=[], help="an agent run directory")
    parser.add_argument("--ensemble", action="append", default=[], metavar="DIR,DIR,...",
                        help="an ensemble of these agent run directories")  # fmt: skip
    parser.add_argument("--critic", help="also time every agent behind this critic's directory")
    parser.add_argument("--json", help="write the figures to this file")
    args = parser.parse_args(argv)
    pairs = {}
    forms = {"--beam": ("BUDGET:K pairs of integers >= 1", 2),
             "--bound": ("BUDGET:K or BUDGET:K:E (BUDGET, K >= 1, E >= 0)", 3)}  # fmt: skip
    for flag, values in (("--beam", args.beam), ("--bound", args.bound)):
        form, longest = forms[flag]
        try:
            pairs[flag] = tuple(tuple(int(v) for v in b.split(":")) for b in values)
            if any(not 2 <= len(b) <= longest or min(b[:2]) < 1 or min(b) < 0
                   for b in pairs[flag]):  # fmt: skip
                raise ValueError
        except ValueError:
            parser.error(f"{flag} takes {form}, got {values}")
    ensembles = tuple(tuple(e.split(",")) for e in args.ensemble)
    if any(len(e) < 2 for e in ensembles):
        parser.error(f"--ensemble takes two or more comma-separated run directories, got "
                     f"{args.ensemble}")  # fmt: skip
    print(f"pinned to core {pin_to_one_core()}", flush=True)
    out = run(args.tasks, tuple(args.planner_seeds), args.it_max, tuple(args.lookahead),
              tuple(args.agent), pairs["--beam"], pairs["--bound"], ensembles,
              args.critic)  # fmt: skip
    print(f"planner-{args.it_max}: {out['planner_time']:.3f} s per task (mean over its seeds)")
    for label, row in out["rows"].items():
        if label.startswith(("planner-", "warm-up")):
            continue
        verdict = "met" if row["ratio"] >= TARGET_RATIO else "missed"
        print(f"{label:40s} {row['ratio']:8.0f}x below the planner: {verdict}")
    if args.json:
        from experiments.provenance import machine_info, utc_now

        command = " ".join(["python -m experiments.speed.decisions", *(argv or sys.argv[1:])])
        out = {"command": command, "machine": machine_info(), "finished": utc_now(), **out}
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
