"""Evaluate any policy, a trained agent or a baseline, with the one harness of the benchmark.

    python -m agents.evaluate --policy {RUN_DIR | MODEL.zip | BASELINE} [--env-id ID]
        [--episodes K | --seeds N [N ...]] [--physics pybullet|model] [--policy-seed S]
        [--out DIR]

``--policy`` is a training run's directory (``python -m agents.train`` output: ``model.zip``,
``config.yaml``) or one of the baseline kinds of :data:`baselines.policies.POLICY_KINDS`
(``random``, ``fixed``, ``greedy``, ``planner``, ``exhaustive``). Tasks: the default (paper's)
task once by default; ``--episodes K`` runs tasks 0..K-1 of the randomized family,
``--seeds`` the given task seeds. A trained agent acts in the encoding of the id it was trained
on (its run's ``env_id``, unless ``--env-id`` names another variant); a baseline acts on the
native ``WholeArmGrasp-v0``. Both run through :func:`baselines.harness.evaluate`, which measures
the executed raw torque cost (eq. 31), success, the mode sequence, the switching times and the
decision wall time per task; ``--out`` receives ``records.csv`` and ``summary.json``. Bad
arguments print one line and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import yaml

from baselines.harness import evaluate, summarize, write_records_csv, write_summary_json
from baselines.policies import POLICY_KINDS, make_policy

__all__ = ["load_policy", "main"]


def load_policy(spec: str, policy_seed: int = 0):
    """The policy named by ``spec`` and the env id it acts on.

    Returns:
        ``(policy, env_id)``.

    Raises:
        ValueError: if ``spec`` is neither a run directory / model file nor a baseline kind.
    """
    path = Path(spec)
    if path.suffix == ".zip" and path.is_file():
        path = path.parent
    if (path / "model.zip").is_file() and (path / "config.yaml").is_file():
        config = yaml.safe_load((path / "config.yaml").read_text())
        name = f"{config['algo']} ({path.name})"
        return make_policy("agent", name=name, run=str(path)), config["env_id"]
    if spec in POLICY_KINDS and spec != "agent":
        params = {"seed": policy_seed} if spec in ("random", "planner") else {}
        return make_policy(spec, **params), "WholeArmGrasp-v0"
    raise ValueError(
        f"--policy {spec!r}: not a training run (a directory with model.zip and config.yaml) "
        f"nor a baseline kind {sorted(set(POLICY_KINDS) - {'agent'})}"
    )


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit status 2
        raise ValueError(message)


def main(argv: Sequence[str] | None = None) -> int:
    parser = _Parser(prog="python -m agents.evaluate", description=__doc__.split("\n\n")[0])
    parser.add_argument("--policy", required=True)
    parser.add_argument("--env-id", default=None)
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--episodes", type=int, default=None)
    group.add_argument("--seeds", type=int, nargs="+", default=None)
    parser.add_argument("--physics", default="pybullet", choices=["pybullet", "model"])
    parser.add_argument("--policy-seed", type=int, default=0)
    parser.add_argument("--out", default=None)
    try:
        args = parser.parse_args(argv)
        if args.episodes is not None and args.episodes < 1:
            raise ValueError(f"--episodes must be >= 1, got {args.episodes}")
        if args.seeds is not None and min(args.seeds) < 0:
            raise ValueError(f"--seeds must be >= 0, got {args.seeds}")
        policy, env_id = load_policy(args.policy, args.policy_seed)
        seeds = (list(range(args.episodes)) if args.episodes else args.seeds) or None
        records = evaluate(policy, args.env_id or env_id, task_seeds=seeds, physics=args.physics)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    summary = summarize(records)
    if args.out:
        out = Path(args.out)
        write_records_csv(records, out / "records.csv")
        write_summary_json(summary, out / "summary.json")
    print(
        json.dumps({"policy": policy.name, "env_id": args.env_id or env_id, **summary}, default=str)
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
