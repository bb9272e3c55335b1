"""An ensemble's action ranking: its stacked numpy pass against its members' torch passes.

    python -m experiments.speed.ranking [--ensemble DIR,DIR,...] [--tasks N] [--calls 200]
        [--repeats 3] [--lookahead 12] [--top-k 5]

A search guided by an :class:`~wag_gym.evaluation.sb3.AgentEnsemble` ranks the agent's actions
at every decision state it opens. Where the members' actors are plain MLPs the ensemble ranks
by one stacked float32 pass in numpy (:class:`~wag_gym.evaluation.sb3.StackedActors`), else by
each member's torch pass. This script times both on the dexterous tier's held-out tasks (the
first ``--tasks``, all 28 by default), pinned to one core, ``physics="model"``:

* per call: ``action_probs`` at each task's first decision state, ``--calls`` times each way,
  and the largest difference between the two probabilities;
* per task: the decision time (``policy.reset``) of the discrepancy-order branch and bound of
  ``--lookahead`` segments over the top ``--top-k`` actions
  (:class:`baselines.policies.GuidedPolicy`), each way in turn on the same task, ``--repeats``
  times, and whether both give the same plan (its actions and cost).

The ensemble is the two shipped dexterous agents by default, or the run directories of
``--ensemble``, comma-separated (e.g. the clones of ``experiments/configs/clone_agent.yaml``).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from experiments.speed.planner import pin_to_one_core

__all__ = ["run", "main"]


def run(
    members: tuple[str, ...] = (),
    n_tasks: int | None = None,
    calls: int = 200,
    repeats: int = 3,
    lookahead: int = 12,
    top_k: int = 5,
) -> dict:
    """Time the two passes; returns per-call times [s], the largest probability difference,
    per-task decision times [s] of each and the tasks whose plans differ."""
    import gymnasium as gym

    from agents import PRETRAINED_DIR
    from baselines.policies import GuidedPolicy
    from wag_gym.envs.task_family import dexterous_split
    from wag_gym.evaluation.sb3 import AgentEnsemble, load_agent

    runs = members or [
        PRETRAINED_DIR / name
        for name in (
            "WholeArmGraspDexterousDiscrete-v0",
            "WholeArmGraspDexterousMismatchDiscrete-v0",
        )
    ]
    agents = [load_agent(run, name=str(run)) for run in runs]
    ensembles = {way: AgentEnsemble(agents, stacked=way) for way in (True, False)}
    if ensembles[True].stacked is None:
        raise SystemExit("the ensemble's actors are not plain MLPs: it has no stacked pass")
    tasks = list(dexterous_split("held_out"))[:n_tasks]
    env = gym.make("WholeArmGraspDexterous-v0", physics="model").unwrapped

    per_call = {True: [], False: []}
    largest = 0.0
    for task in tasks:
        obs, _ = env.reset(options={"task_seed": task})
        masks = ensembles[True].encoding_masks(env)
        probs = {}
        for way, ensemble in ensembles.items():
            probs[way] = ensemble.action_probs(obs, masks)  # (warm)
            t0 = time.perf_counter()
            for _ in range(calls):
                ensemble.action_probs(obs, masks)
            per_call[way].append((time.perf_counter() - t0) / calls)
        largest = max(largest, float(np.abs(probs[True] - probs[False]).max()))

    options = {"max_evaluations": lookahead, "top_k": top_k, "first_found": False,
               "order": "discrepancy"}  # fmt: skip
    per_task = {True: [], False: []}
    differ = []
    for task in tasks:
        plans = {}
        for _ in range(repeats):
            for way, ensemble in ensembles.items():
                env.reset(options={"task_seed": task})
                guided = GuidedPolicy(ensemble, **options)
                t0 = time.perf_counter()
                guided.reset(env)
                per_task[way].append(time.perf_counter() - t0)
                result = guided.result
                plans[way] = ([(int(a[0]), *map(float, a[1])) for a in result.actions],
                              result.cost)  # fmt: skip
        if plans[True] != plans[False]:
            differ.append(task)
    return {
        "tasks": tasks,
        "call": {way: float(np.mean(t)) for way, t in per_call.items()},
        "largest_difference": largest,
        "decision": {way: float(np.mean(t)) for way, t in per_task.items()},
        "plans_differ": differ,
    }


def main(argv: list[str] | None = None) -> int:
    """Command line; prints the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--ensemble",
        default="",
        metavar="DIR,DIR,...",
        help="its run directories (default: shipped)",
    )
    parser.add_argument("--tasks", type=int, default=None, help="the first N held-out tasks")
    parser.add_argument("--calls", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--lookahead", type=int, default=12)
    parser.add_argument("--top-k", type=int, default=5)
    args = parser.parse_args(argv)
    members = tuple(m for m in args.ensemble.split(",") if m)
    if len(members) == 1:
        parser.error(f"--ensemble takes two or more comma-separated run directories, got "
                     f"{args.ensemble!r}")  # fmt: skip
    for flag in ("calls", "repeats", "lookahead", "top_k"):
        if getattr(args, flag) < 1:
            parser.error(f"--{flag.replace('_', '-')} must be >= 1, got {getattr(args, flag)}")
    print(f"pinned to core {pin_to_one_core()}", flush=True)
    out = run(members, args.tasks, args.calls, args.repeats, args.lookahead, args.top_k)
    n = len(out["tasks"])
    stacked, torch_ = out["call"][True], out["call"][False]
    print(f"action_probs per call over {n} tasks: stacked {1e6 * stacked:.0f} us, torch "
          f"{1e6 * torch_:.0f} us ({torch_ / stacked:.1f} times); largest difference "
          f"{out['largest_difference']:.2e}")  # fmt: skip
    stacked, torch_ = out["decision"][True], out["decision"][False]
    differ = out["plans_differ"]
    print(f"discrepancy bound {args.lookahead} top {args.top_k}, decision per task: stacked "
          f"{1e3 * stacked:.1f} ms, torch {1e3 * torch_:.1f} ms ({torch_ / stacked:.2f} times); "
          f"plans differ on {len(differ)} of {n} tasks {differ}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
