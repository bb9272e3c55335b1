"""Ship a training run as a pretrained agent: ``agents/pretrained/{env id}/``.

    python -m agents.ship RUN_DIR [--pretrained-dir agents/pretrained]

Copies the files an agent needs to act and to be cited (:data:`SHIPPED_FILES`: the model, the
resolved config, the package versions, the evaluation and training logs) from a run directory of
:mod:`agents.train` to ``{pretrained-dir}/{env id}/``, the id the run was trained on; an agent
already shipped there is replaced. The benchmark's ``agent`` entries load them by id
(``{kind: agent, params: {pretrained: ENV_ID}}``). The training profile
(``python -m experiments.benchmark --full``) ships its best runs the same way.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import yaml

from agents import PRETRAINED_DIR

__all__ = ["SHIPPED_FILES", "ship_run", "main"]

#: The files of a run that a shipped agent keeps.
SHIPPED_FILES = (
    "model.zip",
    "vecnormalize.pkl",
    "config.yaml",
    "versions.json",
    "evaluations.csv",
    "progress.csv",
)


def ship_run(run_dir: str | Path, pretrained_dir: str | Path = PRETRAINED_DIR) -> Path:
    """Copy the run's :data:`SHIPPED_FILES` to ``{pretrained_dir}/{its env id}/``.

    Returns:
        The directory written.

    Raises:
        ValueError: when ``run_dir`` has no ``model.zip`` or ``config.yaml``.
    """
    run_dir = Path(run_dir)
    for name in ("model.zip", "config.yaml"):
        if not (run_dir / name).is_file():
            raise ValueError(f"{str(run_dir)!r} is not a finished training run: no {name}")
    env_id = str(yaml.safe_load((run_dir / "config.yaml").read_text())["env_id"])
    target = Path(pretrained_dir) / env_id.removeprefix("wag_gym:")
    if target.exists():
        shutil.rmtree(target)
    target.mkdir(parents=True)
    for name in SHIPPED_FILES:
        if (run_dir / name).is_file():
            shutil.copy2(run_dir / name, target / name)
    return target


def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status."""
    from wag_gym.cli import ArgumentParser, report

    parser = ArgumentParser(prog="python -m agents.ship", description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", help="a run directory of python -m agents.train")
    parser.add_argument("--pretrained-dir", default=str(PRETRAINED_DIR), help="where to ship")
    try:
        args = parser.parse_args(argv)
        target = ship_run(args.run_dir, args.pretrained_dir)
    except (ValueError, OSError) as exc:
        return report(exc)
    print(f"shipped {args.run_dir} to {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
