"""The experiments pipeline: every table and figure under ``results/`` comes from here.

* :mod:`experiments.benchmark` - the main job: every baseline and the shipped agents through the
  one harness on the default task and held-out tasks (``results/benchmark``); ``--full``
  retrains the agents first (:mod:`experiments.training_profile`, ``results/learning_curves``);
* :mod:`experiments.paper` - the reproduction of the paper's section 5 (``results/paper``);
* :mod:`experiments.reachable_set` - which fraction of the wide task family each capability
  solves, and what stops the rest (``results/reachable_set``);
* :mod:`experiments.link_friction` - per-link friction (a padded distal link, a smooth
  proximal one) as a lever on the study's hard draws (``results/link_friction``);
* :mod:`experiments.dexterous_tier` - the dexterous tier from the study's records
  (``wag_gym/envs/data/dexterous_tier.json``, ``results/dexterous_tier``);
* :mod:`experiments.agent_limits` - what limits the agents on the tier: the encoding's bound,
  the fit, imitation (``results/agent_limits``);
* :mod:`experiments.clone_agent` - the tier's agent by behaviour cloning of the encoding's
  bound plans on the train split and many wide-family draws (``results/dexterous_clone``);
* :mod:`experiments.segment_critic` - a critic of the agents' decisions learned from every
  segment those searches solved, and the agents behind it (``results/segment_critic``);
* :mod:`experiments.task_features` - clones of the same demonstrations that also observe the
  task's friction, semi-axes, mass and link radius (``results/task_features``);
* :mod:`experiments.dagger` - dataset aggregation: the clones rolled out on their taught tasks,
  the expert's labels on the states they reach, the clones fitted again (``results/dagger``);
* :mod:`experiments.closed_loop` - the closed loop on PyBullet's measured state under
  model-plant mismatch: open-loop replays against re-planning (``results/closed_loop``);
* :mod:`experiments.segment_costs` - executed against planned cost per segment, open loop
  against closed loop, without mismatch (``results/segment_costs``);
* :mod:`experiments.mismatch_limits` - what limits the closed loop under mismatch: what each
  drawn plant admits in the model, and which drawn quantity breaks the execution
  (``results/mismatch_limits``);
* :mod:`experiments.evaluate` - one policy (a trained run or a baseline) through the harness;
* :mod:`experiments.run_planner` - the paper's planner on one task, replayed and drawn;
* :mod:`experiments.hybrid_toy` - HybridPPO against the argmax Box encoding on the hybrid toy
  (``results/hybrid_toy``);
* :mod:`experiments.figures` - the figures (transition graph, snapshots, forces);
* :mod:`experiments.sweep` - the experiments' independent units (an episode, a draw, a training
  run) in process or as Ray tasks (``--ray``, ``--ray-address``), stored as they finish;
* :mod:`experiments.speed` - the speed benchmarks (inverse problem, environment, planner, a
  sweep serial against Ray: ``results/sweep``, ``results/sweep_dexterous``);
* :mod:`experiments.stress` - memory and robustness under many resets and steps.

Configs live in ``experiments/configs/`` and are read by the one loader
(:func:`wag_gym.evaluation.config.load_config`).
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from pathlib import Path

CONFIG_DIR = Path(__file__).resolve().parent / "configs"


def experiment_parser(module: str, doc: str, config: str | Path, out: str):
    """The command line the config-driven studies share: ``--config``, ``--out``, ``--quick``
    and ``--no-progress`` (a :class:`wag_gym.cli.ArgumentParser`; add the study's own).

    Args:
        module: The study's module name (``python -m experiments.<module>``).
        doc: Its module docstring (the first line is the description).
        config: The default config.
        out: The default output directory.
    """
    from wag_gym.cli import ArgumentParser

    parser = ArgumentParser(prog=f"python -m experiments.{module}", description=doc.splitlines()[0])
    parser.add_argument("--config", default=str(config), help="settings (YAML)")
    parser.add_argument("--out", default=out, help="output directory")
    parser.add_argument("--quick", action="store_true", help="the config's tiny 'quick' overlay")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def study_command(module: str, args, cfg: dict, default_config: str | Path) -> str:
    """The command line a study's results record: ``python -m experiments.<module>``, with
    ``--quick`` and with ``--config`` when it is not the study's default (``args`` from
    :func:`experiment_parser`, ``cfg`` the config as loaded)."""
    command = f"python -m experiments.{module}" + (" --quick" if args.quick else "")
    if args.config != str(default_config):
        command += f" --config {cfg['path']}"
    return command


def study_main(main: Callable[..., int]) -> Callable[..., int]:
    """Decorate a config-driven study's ``main(argv)`` with the studies' exit statuses.

    A bad argument, config value or path (``ValueError``, ``OSError``) prints one line and
    returns 2 (:func:`wag_gym.cli.report`); a unit of the study that raised (``RuntimeError``,
    the others stored to resume from) prints one line and returns 1; else ``main``'s status.
    """

    @functools.wraps(main)
    def wrapper(argv: list[str] | None = None) -> int:
        from wag_gym.cli import report

        try:
            return main(argv)
        except (ValueError, OSError) as exc:
            return report(exc)
        except RuntimeError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1

    return wrapper
