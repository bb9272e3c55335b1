"""Run directories of ``agents.train``: checkpoints, resumed runs, the output directory.

A run never writes into another run: :func:`check_out` refuses a non-empty ``--out`` unless told
to overwrite a run, and a resumed run gets a new directory (:func:`default_resume_out`) that
records its source. :func:`checkpoint_info` reads a checkpoint's algorithm and step count from
the zip itself, so that resuming with another algorithm is refused before anything is built.
"""

from __future__ import annotations

import contextlib
import json
import tempfile
import zipfile
from pathlib import Path

import yaml

from wag_gym.cli import UsageError

__all__ = ["checkpoint_info", "source_run", "default_resume_out", "check_out"]


def checkpoint_info(path: str | Path) -> tuple[str | None, int | None]:
    """The algorithm and step count of a Stable-Baselines3 zip, read from its ``data`` entry.

    The policy class tells HybridPPO, MaskablePPO, DQN and SAC apart; PPO and A2C share
    ``ActorCriticPolicy`` and differ by PPO's ``clip_range``. When the zip does not tell, the
    ``algo`` of the run's ``config.yaml`` (beside the zip, or above its ``checkpoints/``) does.

    Returns:
        ``(algo, num_timesteps)``; ``algo`` None when neither source tells it.

    Raises:
        UsageError: if the file is not a Stable-Baselines3 zip.
    """
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, KeyError, OSError, ValueError):
        raise UsageError(
            f"--resume {str(path)!r} is not a Stable-Baselines3 model (a .zip with a 'data' entry)"
        ) from None
    if not isinstance(data, dict):
        raise UsageError(f"--resume {str(path)!r}: its 'data' entry is not an SB3 model's mapping")
    steps = data.get("num_timesteps")
    steps = int(steps) if isinstance(steps, int) else None
    policy = data.get("policy_class")
    module = str(policy.get("__module__", "")) if isinstance(policy, dict) else ""
    algo = None
    if module.startswith("agents.hybrid"):
        algo = "hybrid_ppo"
    elif "maskable" in module:
        algo = "maskable_ppo"
    elif module.startswith("stable_baselines3.dqn"):
        algo = "dqn"
    elif module.startswith("stable_baselines3.sac"):
        algo = "sac"
    elif module == "stable_baselines3.common.policies":
        algo = "ppo" if "clip_range" in data else "a2c"
    if algo is None:
        run = source_run(path)
        config = run / "config.yaml" if run is not None else None
        if config is not None and config.is_file():
            with contextlib.suppress(Exception):
                algo = (yaml.safe_load(config.read_text()) or {}).get("algo")
    return algo, steps


def source_run(checkpoint: Path) -> Path | None:
    """The run directory a checkpoint belongs to (``config.yaml`` beside it or above)."""
    folder = checkpoint.parent
    if folder.name == "checkpoints" and (folder.parent / "config.yaml").is_file():
        return folder.parent
    if (folder / "config.yaml").is_file():
        return folder
    return None


def default_resume_out(checkpoint: str | Path) -> Path:
    """A fresh directory for a run resumed from ``checkpoint``, never the checkpoint's own.

    ``{run}-resumed`` next to the source run (see :func:`source_run`), or
    ``{zip without .zip}-resumed`` beside a zip outside a run; ``-resumed-2``, ``-resumed-3``,
    ... when that exists and is not empty.
    """
    checkpoint = Path(checkpoint)
    base = source_run(checkpoint) or checkpoint.with_suffix("")
    out, n = base.with_name(f"{base.name}-resumed"), 2
    while _non_empty(out):
        out, n = base.with_name(f"{base.name}-resumed-{n}"), n + 1
    return out


def _non_empty(path: Path) -> bool:
    return path.exists() and (not path.is_dir() or any(path.iterdir()))


def check_out(out: Path, overwrite: bool, resume: str | None) -> bool:
    """Check that a run may write ``out`` (creating it); returns whether it was created.

    Raises:
        UsageError: when ``out`` is a file, holds a run and ``overwrite`` is false, is not a run
            and not empty (``overwrite`` only replaces a run), is or contains the current
            directory or the ``resume`` checkpoint's folder, or cannot be created or written.
    """
    where = f"--out {str(out)!r}"
    full = out.resolve()
    if resume is not None:
        source = Path(resume).resolve()
        if full == source.parent or full in source.parents:
            raise UsageError(
                f"{where} is the folder of the --resume checkpoint or contains it; a resumed run "
                f"writes a new directory (leave --out out for {str(default_resume_out(resume))!r})"
            )
    if full == Path.cwd().resolve() or full in Path.cwd().resolve().parents:
        raise UsageError(f"{where} is the current directory or above it; name a run directory")
    if out.exists() and not out.is_dir():
        raise UsageError(f"{where} exists and is not a directory")
    if _non_empty(out):
        if not overwrite:
            names = sorted(p.name for p in out.iterdir())
            listing = ", ".join(names[:4]) + (", ..." if len(names) > 4 else "")
            raise UsageError(
                f"{where} already holds a run ({listing}); pass --overwrite to replace it or "
                f"choose another --out"
            )
        if not (out / "config.yaml").is_file():
            raise UsageError(
                f"{where} is not empty and holds no config.yaml: --overwrite only replaces a "
                f"training run's directory"
            )
    created = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        raise UsageError(f"{where} cannot be written: {exc.strerror or exc}") from None
    return created
