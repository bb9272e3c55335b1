"""Provenance of a result: the machine, the commit, the config's hash, the date."""

from __future__ import annotations

import datetime
import hashlib
import os
import platform
import subprocess
from pathlib import Path

import numpy as np

__all__ = ["machine_info", "file_sha256", "utc_now", "study_provenance", "provenance_line"]


def machine_info() -> dict:
    """The machine, Python, numpy and the git commit (when run from a checkout)."""
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=False,
            cwd=Path(__file__).parent,
            timeout=10,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit = ""
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "python": platform.python_version(),
        "cpus": cpus,
        "numpy": np.__version__,
        "commit": commit,
    }


def file_sha256(path: str | Path) -> str:
    """The SHA-256 of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def utc_now() -> str:
    """The current UTC time, ISO 8601 to the second."""
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def study_provenance(command: str, cfg: dict, keys) -> dict:
    """The head of a config-driven study's ``summary.json``: its command, its config (path for
    display and SHA-256), the config's ``keys`` as run, the machine and the time it finished."""
    from wag_gym.evaluation.config import display_path

    return {
        "command": command,
        "config": display_path(cfg["path"]),
        "config_sha256": file_sha256(cfg["path"]),
        "settings": {k: cfg.get(k) for k in keys},
        "machine": machine_info(),
        "finished": utc_now(),
    }


def provenance_line(summary: dict) -> str:
    """The opening of a study table's provenance line, from its ``summary.json``
    (:func:`study_provenance`'s head plus ``backend`` and ``wall_time``): the command, the
    commit, the finishing time, the machine, the units' backend and the wall time."""
    s, m = summary, summary["machine"]
    return (
        f"`{s['command']}` at commit {m['commit']}, {s['finished']} UTC, on {m['platform']} "
        f"({m['processor']}, {m['cpus']} CPUs; units {s['backend']}); wall time "
        f"{s['wall_time']:.0f} s"
    )
