"""The one config loader: YAML files with known keys and a ``quick`` overlay.

Every config of the project (the benchmark's, the training profile's, the paper
reproduction's, the algorithms' hyperparameters) is read by :func:`read_yaml`, and the
experiment configs by :func:`load_config`, which also applies the one ``quick`` dialect: the
config's ``quick`` mapping is deep-merged over it (mappings merge key by key, anything else,
lists included, is replaced). Every error is a :class:`UsageError` with one line naming the file
and the key.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import yaml

from wag_gym.cli import UsageError

__all__ = ["UsageError", "read_yaml", "deep_merge", "load_config", "display_path"]


def display_path(path: str | Path) -> str:
    """``path`` relative to the working directory when it lies below it, else as given."""
    path = Path(path)
    try:
        return str(path.resolve().relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def read_yaml(path: str | Path) -> Any:
    """The YAML document of ``path``.

    Raises:
        UsageError: for a missing, unreadable or malformed file.
    """
    path = Path(path)
    if not path.is_file():
        raise UsageError(f"config {str(path)!r} does not exist")
    try:
        return yaml.safe_load(path.read_text())
    except OSError as exc:
        raise UsageError(f"config {str(path)!r} cannot be read ({exc.strerror or exc})") from None
    except yaml.YAMLError as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UsageError(f"config {str(path)!r} is not valid YAML ({first})") from None


def deep_merge(base: dict, extra: dict) -> dict:
    """``base`` with ``extra`` merged in: mappings key by key, other values replaced."""
    out = copy.deepcopy(base)
    for key, value in extra.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def load_config(path: str | Path, known: Iterable[str], quick: bool = False) -> dict:
    """Read an experiment config: a mapping of ``known`` keys and an optional ``quick`` overlay.

    Args:
        path: The YAML file.
        known: The keys the config may have (besides ``quick``).
        quick: Deep-merge the config's ``quick`` mapping over it.

    Returns:
        The config (``quick`` removed), with ``path`` (for display) and ``quick`` (bool) added.

    Raises:
        UsageError: for a missing or malformed file, a non-mapping, or unknown keys (in the
            config or in its ``quick`` overlay).
    """
    known = set(known)
    cfg = read_yaml(path)
    if cfg is None:
        cfg = {}
    if not isinstance(cfg, dict):
        raise UsageError(f"config {str(path)!r} must be a mapping")
    unknown = set(cfg) - known - {"quick"}
    if unknown:
        raise UsageError(f"config {str(path)!r}: unknown keys {sorted(unknown)}")
    overlay = cfg.pop("quick", None) or {}
    if not isinstance(overlay, dict):
        raise UsageError(f"config {str(path)!r}: 'quick' must be a mapping")
    bad = set(overlay) - known
    if bad:
        raise UsageError(f"config {str(path)!r}: unknown quick keys {sorted(bad)}")
    if quick:
        cfg = deep_merge(cfg, overlay)
    cfg["path"] = display_path(path)
    cfg["quick"] = bool(quick)
    return cfg
