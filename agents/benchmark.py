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

import sys

from baselines import run_all

DEFAULT_CONFIG = "agents/configs/benchmark.yaml"


def main(argv: list[str] | None = None) -> int:
    """``baselines.run_all`` with the benchmark's config and output, without the paper part.

    Accepts ``run_all``'s options (``--config``, ``--out``, ``--quick``); given ones win.
    """
    defaults = ["--config", DEFAULT_CONFIG, "--out", "results/benchmark", "--no-paper"]
    return run_all.main(defaults + list(sys.argv[1:] if argv is None else argv))


if __name__ == "__main__":
    sys.exit(main())
