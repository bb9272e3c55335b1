"""The benchmark: baselines and the shipped pretrained agents through one harness (the main job).

    python -m agents.benchmark [--config agents/configs/benchmark.yaml] [--out results/benchmark]
        [--quick]
    python -m agents.benchmark --full [--full-config agents/configs/full.yaml] [--runs runs/full]
        [--curves-out results/learning_curves] [--pretrained-dir agents/pretrained] [--reuse]

Evaluates every entry of the config (the baselines of :mod:`baselines.run_all` and the
pretrained agents of ``agents/pretrained/``, kind ``agent``) on the default task and the seeded
task set, executed in PyBullet, and writes ``table.md``/``table.csv`` (success, executed torque
cost mean and spread, cost ratio to the exhaustive grid, decision wall time per task,
inverse-problem evaluations), ``records.csv``, ``summary.json`` and the figures of the default
task (the planner's and every agent's mode sequence) under ``--out``. It reuses
:func:`baselines.run_all.run` (the paper reproduction is left to ``python -m baselines.run_all``),
so agents and baselines are measured by the same code.

``--full`` first retrains every agent on several seeds (:mod:`agents.full`: learning curves into
``--curves-out``, the best agent of each variant copied into ``--pretrained-dir``), then runs the
benchmark on the agents it trained. ``--quick`` gives tiny budgets to both parts (the tests).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import yaml

from agents.common import UsageError
from baselines import run_all

DEFAULT_CONFIG = "agents/configs/benchmark.yaml"
SHIPPED_DIR = "agents/pretrained"


def _with_pretrained_dir(config: str, pretrained_dir: str, tmp: str) -> str:
    """``config`` with its agents' ``run`` paths moved from ``agents/pretrained`` to another
    directory (a copy written into ``tmp``), or ``config`` itself when nothing moves."""
    if Path(pretrained_dir).resolve() == Path(SHIPPED_DIR).resolve():
        return config
    cfg = yaml.safe_load(Path(config).read_text())
    for entry in cfg.get("baselines") or []:
        run = (entry.get("params") or {}).get("run")
        if entry.get("kind") == "agent" and run and Path(run).parent == Path(SHIPPED_DIR):
            entry["params"]["run"] = str(Path(pretrained_dir) / Path(run).name)
    path = Path(tmp) / Path(config).name
    path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    return str(path)


def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status.

    The options not listed in the module docstring's ``--full`` line are ``baselines.run_all``'s
    (``--config``, ``--out``, ``--quick``, ...); given ones win over the benchmark's defaults.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(prog="python -m agents.benchmark", add_help=False)
    parser.add_argument("--full", action="store_true")
    parser.add_argument("--full-config", default=None)
    parser.add_argument("--runs", default="runs/full")
    parser.add_argument("--curves-out", default="results/learning_curves")
    parser.add_argument("--pretrained-dir", default=SHIPPED_DIR)
    parser.add_argument("--reuse", action="store_true")
    parser.add_argument("--config", default=DEFAULT_CONFIG)
    if "-h" in argv or "--help" in argv:
        print(__doc__)
        return 0
    args, rest = parser.parse_known_args(argv)
    quick = "--quick" in rest
    with tempfile.TemporaryDirectory() as tmp:
        config = args.config
        if args.full:
            from agents import full

            try:
                res = full.run_full(
                    args.full_config or full.FULL_CONFIG,
                    args.runs,
                    args.curves_out,
                    args.pretrained_dir,
                    quick=quick,
                    reuse=args.reuse,
                )
            except UsageError as exc:
                print(f"error: {exc}", file=sys.stderr)
                return 2
            print(
                f"full profile: trained {len(res['durations'])} runs in {res['train_time']:.0f} s; "
                f"curves in {args.curves_out}; agents in {args.pretrained_dir}"
            )
            config = _with_pretrained_dir(config, args.pretrained_dir, tmp)
        defaults = ["--config", config, "--out", "results/benchmark", "--no-paper"]
        return run_all.main(defaults + rest)


if __name__ == "__main__":
    sys.exit(main())
