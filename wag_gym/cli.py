"""Conventions shared by every command line of the project.

Bad arguments print one line on stderr (``error: ...``) and exit with status 2, never a
traceback: :class:`ArgumentParser` turns argparse's own errors into :class:`UsageError` (a
``ValueError``), which every ``main`` catches along with its own checks' errors and reports with
:func:`report`. :func:`writable_dir` checks an output directory before any work is done.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["UsageError", "ArgumentParser", "report", "writable_dir", "integer_at_least"]


class UsageError(ValueError):
    """A bad command line or config value; the CLIs report it on one line and exit with 2."""


class ArgumentParser(argparse.ArgumentParser):
    """An argument parser whose errors raise :class:`UsageError` instead of exiting."""

    def error(self, message: str):  # noqa: D102 - argparse API
        raise UsageError(message)


def report(exc: BaseException) -> int:
    """Print ``error: <exc>`` as one line on stderr; returns the exit status 2."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    print(f"error: {text}", file=sys.stderr)
    return 2


def writable_dir(path: str | Path, option: str = "--out") -> Path:
    """``path`` as a directory that exists and can be written (created if needed).

    Raises:
        UsageError: naming the option, the path and the reason.
    """
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        reason = exc.strerror or exc
        raise UsageError(f"{option} {str(path)!r}: not a writable directory ({reason})") from None
    return path


def integer_at_least(minimum: int):
    """An argparse ``type``: an integer >= ``minimum`` (argparse names the option)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {value}")
        return value

    return parse
