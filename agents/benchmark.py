"""The benchmark: baselines and the shipped pretrained agents through one harness (the main job).

    python -m agents.benchmark [--config agents/configs/benchmark.yaml] [--out results/benchmark]
        [--quick]

Evaluates every entry of the config (the baselines of :mod:`baselines.run_all` and the
pretrained agents of ``agents/pretrained/``, kind ``agent``) on the default task and the seeded
task set, executed in PyBullet, and writes ``table.md``/``table.csv`` (success, executed torque
cost mean and spread, cost ratio to the exhaustive grid, decision wall time per task,
inverse-problem evaluations), ``records.csv``, ``summary.json`` and the figures of the default
task under ``--out``. It reuses :func:`baselines.run_all.run` (the paper reproduction is left to
``python -m baselines.run_all``), so agents and baselines are measured by the same code.
"""

from __future__ import annotations

import argparse
import sys

from baselines import run_all

DEFAULT_CONFIG = "agents/configs/benchmark.yaml"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m agents.benchmark", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--config", default=DEFAULT_CONFIG)
    parser.add_argument("--out", default="results/benchmark")
    parser.add_argument("--quick", action="store_true", help="tiny budgets (for the tests)")
    args = parser.parse_args(argv)
    try:
        result = run_all.run(args.config, args.out, quick=args.quick, with_paper=False)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.out}/table.md ({result['meta']['run_time']:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
