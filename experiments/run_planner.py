"""Plan with the paper's randomized planner and replay the plan in PyBullet, from the shell.

``python -m experiments.run_planner --it-max 2 --seed 0 [--task default|random:N]
[--physics pybullet] [--out DIR]``

Runs :class:`~baselines.planner.RandomizedPlanner` (section 4.2) on the task, replays its chosen
modes and switching times through ``WholeArmGrasp-v0`` (:class:`baselines.policies.PlannerPolicy`
and the harness) and prints the chosen mode sequence (canonical strings), the switching times,
the planned cost (eq. 31, model) and the executed cost (the torques applied in PyBullet), the
success and the failure if any. With ``--out`` it also writes the transition graph, snapshots and
force figures (:func:`experiments.figures.episode_figures`) and ``trajectory.csv``
(:func:`wag_gym.export.write_episode_csv`). ``--task random:N`` is task ``N`` of the randomized
family. Bad arguments print a one-line error and exit with status 2.
"""

from __future__ import annotations

import re
import sys

from wag_gym.cli import ArgumentParser, integer_at_least, report, writable_dir

__all__ = ["parse_task", "main"]


def parse_task(spec: str) -> int | None:
    """``"default"`` -> None, ``"random:N"`` -> ``N``.

    Raises:
        ValueError: for any other form or a negative ``N``.
    """
    if spec == "default":
        return None
    m = re.fullmatch(r"random:(\d+)", spec.strip())
    if not m:
        raise ValueError(f"--task {spec!r}: expected 'default' or 'random:N' with N >= 0")
    return int(m.group(1))


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the exit status (2 for bad arguments)."""
    parser = ArgumentParser(
        prog="python -m experiments.run_planner",
        description="Plan with the paper's randomized planner (section 4.2) and replay the plan "
        "through WholeArmGrasp-v0; print the modes, switching times and costs.",
    )
    parser.add_argument(
        "--it-max",
        type=integer_at_least(1),
        default=2,
        help="generations of subgoals (the paper's it_max; default 2)",
    )
    parser.add_argument(
        "--seed", type=integer_at_least(0), default=0, help="the planner's seed (default 0)"
    )
    parser.add_argument(
        "--task",
        default="default",
        help="'default' (the paper's task) or 'random:N' (task N of the randomized family)",
    )
    parser.add_argument(
        "--physics",
        choices=("pybullet", "model"),
        default="pybullet",
        help="where the plan is replayed (default pybullet)",
    )
    parser.add_argument(
        "--out", default=None, help="directory for the figures and trajectory.csv (optional)"
    )
    try:
        args = parser.parse_args(argv)
        task_seed = parse_task(args.task)
        if args.out is not None:
            writable_dir(args.out)
    except ValueError as exc:
        return report(exc)
    from baselines.policies import PlannerPolicy
    from experiments.figures import episode_figures
    from wag_gym.evaluation.harness import evaluate

    policy = PlannerPolicy(it_max=args.it_max, seed=args.seed)
    written = []

    def draw(env, record) -> None:
        if args.out is not None:
            label = f"task {args.task}, it_max = {args.it_max}, seed {args.seed}"
            written.extend(episode_figures(env, policy.result, args.out, label))

    [record] = evaluate(
        policy, "WholeArmGrasp-v0", [task_seed], physics=args.physics, on_episode=draw
    )
    res = policy.result
    print(f"task: {args.task}  planner: it_max={args.it_max} seed={args.seed}")
    if not res.found:
        print(f"planner found no plan ({res.n_evaluations} evaluations); failures: {res.failures}")
    print(f"modes: {' '.join(res.modes) if res.found else '-'}")
    print(f"switch_times: {' '.join(f'{t:.3f}' for t in res.switch_times) or '-'}")
    print(f"planned_cost: {res.cost:.4f}" if res.found else "planned_cost: -")
    print(f"executed_modes: {' '.join(record.modes)}")
    print(f"executed_cost ({record.physics}): {record.cost:.4f}")
    print(f"success: {record.success}" + (f"  failure: {record.failure}" if record.failure else ""))
    print(f"evaluations: {res.n_evaluations}  planning wall time: {res.wall_time:.3f} s")
    for path in written:
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
