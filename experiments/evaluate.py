"""Evaluate any policy, a trained agent or a baseline, with the one harness of the benchmark.

    python -m experiments.evaluate --policy {RUN_DIR | MODEL.zip | BASELINE} [--env-id ID]
        [--episodes K | --seeds N [N ...]] [--physics pybullet|model] [--policy-seed S]
        [--out DIR]

``--policy`` is a training run's directory (``python -m agents.train`` output: ``model.zip``,
``config.yaml``), or one of the baseline kinds of :data:`baselines.policies.POLICY_KINDS`
(``random``, ``fixed``, ``greedy``, ``planner``, ``exhaustive``, ``receding``). Tasks: the
default (paper's) task once by default; ``--episodes K`` runs tasks 0..K-1 of the randomized
family, ``--seeds`` the given task seeds. Every policy acts on the native environment through
:func:`wag_gym.evaluation.harness.evaluate` (a trained agent decodes its own encoding), so
``--env-id`` may name any registered id: it only sets the env's arguments (the task family of a
random id). The harness measures the executed raw torque cost (eq. 31), success, the mode
sequence, the switching times and the decision wall time per task; ``--out`` receives
``records.csv`` and ``summary.json``. Bad arguments print one line and exit with status 2.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path

from wag_gym.cli import ArgumentParser, UsageError, report, writable_dir

__all__ = ["load_policy", "main"]

BASELINE_KINDS = ("random", "fixed", "greedy", "planner", "exhaustive", "receding")


def load_policy(spec: str, policy_seed: int = 0):
    """The policy named by ``spec`` and the env id it acts on by default.

    Returns:
        ``(policy, env_id)``: a run's training id, ``WholeArmGrasp-v0`` for a baseline.

    Raises:
        UsageError: if ``spec`` is neither a run directory / model file nor a baseline kind.
    """
    if spec in BASELINE_KINDS:
        from baselines.policies import make_policy

        params = {"seed": policy_seed} if spec in ("random", "planner", "receding") else {}
        return make_policy(spec, **params), "WholeArmGrasp-v0"
    path = Path(spec)
    if path.suffix == ".zip":
        path = path.parent
    if not path.is_dir():
        raise UsageError(
            f"--policy {spec!r}: not a training run (a directory with model.zip and config.yaml) "
            f"nor a baseline kind {list(BASELINE_KINDS)}"
        )
    import agents  # noqa: F401  (registers the agents' own algorithms: hybrid_ppo)
    from wag_gym.evaluation.sb3 import load_agent, read_run_config

    config = read_run_config(path)
    return load_agent(path, name=f"{config['algo']} ({path.name})"), config["env_id"]


def parser() -> ArgumentParser:
    """The command line's parser (see the module docstring)."""
    p = ArgumentParser(
        prog="python -m experiments.evaluate",
        description="Evaluate a trained agent or a baseline through the benchmark's harness and "
        "print a JSON summary (success, executed torque cost, decision time).",
    )
    p.add_argument(
        "--policy",
        required=True,
        help="a training run directory (or its model.zip), or a baseline: "
        + ", ".join(BASELINE_KINDS),
    )
    p.add_argument(
        "--env-id",
        default=None,
        help="registered env id whose arguments (task family) to use; default: the run's "
        "training id, WholeArmGrasp-v0 for a baseline",
    )
    group = p.add_mutually_exclusive_group()
    group.add_argument(
        "--episodes", type=int, default=None, help="run tasks 0..K-1 of the randomized family"
    )
    group.add_argument(
        "--seeds", type=int, nargs="+", default=None, help="run these task seeds of the family"
    )
    p.add_argument(
        "--physics",
        default="pybullet",
        choices=["pybullet", "model"],
        help="execute in PyBullet (default) or with the analytic model only",
    )
    p.add_argument(
        "--policy-seed", type=int, default=0, help="seed of the random and planner baselines"
    )
    p.add_argument("--out", default=None, help="directory for records.csv and summary.json")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status."""
    try:
        args = parser().parse_args(argv)
        if args.episodes is not None and args.episodes < 1:
            raise UsageError(f"--episodes must be >= 1, got {args.episodes}")
        if args.seeds is not None and min(args.seeds) < 0:
            raise UsageError(f"--seeds must be >= 0, got {args.seeds}")
        if args.policy_seed < 0:
            raise UsageError(f"--policy-seed must be >= 0, got {args.policy_seed}")
        out = None if args.out is None else writable_dir(args.out)
        from wag_gym.evaluation.harness import (
            evaluate,
            summarize,
            write_records_csv,
            write_summary_json,
        )

        policy, env_id = load_policy(args.policy, args.policy_seed)
        env_id = args.env_id or env_id
        seeds = (list(range(args.episodes)) if args.episodes else args.seeds) or None
        records = evaluate(policy, env_id, task_seeds=seeds, physics=args.physics)
    except ValueError as exc:
        return report(exc)
    summary = summarize(records)
    if out is not None:
        write_records_csv(records, out / "records.csv")
        write_summary_json(summary, out / "summary.json")
    print(json.dumps({"policy": policy.name, "env_id": env_id, **summary}, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
