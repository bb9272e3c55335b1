"""Evaluate a hybrid plan (modes and switching times) on a task, from Python or the command line.

Command line::

    python -m wag_gym.plan --modes -R-R,-R-S --switch-times 1.0 [--task FILE] [--out DIR]

prints a one-line JSON summary (feasible, cost, first failure, contact events) and, with
``--out``, writes ``trajectory.csv`` (one row per instant) and ``summary.json``. Mode strings may
begin with ``-``: both ``--modes=-R-R`` and ``--modes -R-R`` work. ``--task`` names a JSON or YAML
file of :class:`~wag_gym.task.TaskParams` fields that override the defaults (the paper's task).
Bad arguments print a one-line error and exit with status 2.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

from wag_gym.mechanics.inverse import PlanResult, evaluate_plan
from wag_gym.task import DEFAULT_TASK, TaskParams

__all__ = ["trajectory_columns", "write_trajectory_csv", "load_task", "main"]

_LINKS = (1, 2, 3, 4)


def trajectory_columns() -> list[str]:
    """Columns of ``trajectory.csv`` (links numbered 1..4 like the joints)."""
    cols = ["t", "segment", "x", "z", "phi", "x_dot", "z_dot", "phi_dot"]
    cols += [f"theta{i}" for i in _LINKS] + [f"theta{i}_dot" for i in _LINKS]
    cols += [f"tau{i}" for i in _LINKS] + ["mode"]
    cols += [f"fN{i}" for i in _LINKS] + [f"fT{i}" for i in _LINKS] + [f"vT{i}" for i in _LINKS]
    return cols


def trajectory_rows(result: PlanResult) -> list[list]:
    """The rows of ``trajectory.csv`` for a plan result."""
    rows = []
    for i in range(len(result.t)):
        rows.append(
            [
                float(result.t[i]),
                int(result.segment[i]),
                *result.q[i],
                *result.q_dot[i],
                *result.theta[i],
                *result.theta_dot[i],
                *result.tau[i],
                result.modes[i],
                *result.f_n[i],
                *result.f_t[i],
                *result.slip_velocity[i],
            ]
        )
    return rows


def write_trajectory_csv(
    result: PlanResult, path: str | Path, extra: dict[str, np.ndarray] | None = None
) -> Path:
    """Write ``trajectory.csv``; ``extra`` adds columns (name -> per-instant values)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    extra = extra or {}
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(trajectory_columns() + list(extra))
        for i, row in enumerate(trajectory_rows(result)):
            w.writerow(
                [f"{v:.10g}" if isinstance(v, float) else v for v in row]
                + [extra[k][i] for k in extra]
            )
    return path


def load_task(spec: str | None) -> TaskParams:
    """The default task, or the defaults overridden by a JSON/YAML file of TaskParams fields."""
    if spec in (None, "", "default"):
        return DEFAULT_TASK
    path = Path(spec)
    if not path.is_file():
        raise ValueError(f"--task {spec!r}: no such file (expected 'default' or a JSON/YAML file)")
    text = path.read_text()
    if path.suffix in (".yaml", ".yml"):
        import yaml

        data = yaml.safe_load(text)
    else:
        data = json.loads(text)
    if not isinstance(data, dict):
        raise ValueError(f"--task {spec!r}: expected a mapping of TaskParams fields")
    fields = set(TaskParams.__dataclass_fields__)
    unknown = set(data) - fields
    if unknown:
        raise ValueError(
            f"--task {spec!r}: unknown fields {sorted(unknown)}; known: {sorted(fields)}"
        )
    return DEFAULT_TASK.replace(**data)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit status 2
        raise ValueError(message)


def _join_dash_values(argv: list[str], options: tuple[str, ...]) -> list[str]:
    """Turn ``--modes -R-R`` into ``--modes=-R-R`` so values may start with '-'."""
    out = []
    i = 0
    while i < len(argv):
        if argv[i] in options and i + 1 < len(argv):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def _parse_times(text: str) -> list[float]:
    if not text.strip():
        return []
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"--switch-times {text!r}: expected comma-separated numbers") from None


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = _Parser(prog="python -m wag_gym.plan", description=__doc__.split("\n\n")[0])
    parser.add_argument("--modes", required=True, help="comma-separated modes, e.g. -R-R,-S-R")
    parser.add_argument("--switch-times", default="", help="comma-separated switching times [s]")
    parser.add_argument("--task", default="default", help="'default' or a JSON/YAML file")
    parser.add_argument("--out", default=None, help="directory for trajectory.csv and summary.json")
    try:
        args = parser.parse_args(_join_dash_values(argv, ("--modes", "--switch-times")))
        task = load_task(args.task)
        modes = [m for m in args.modes.split(",")]
        result = evaluate_plan(task, modes, _parse_times(args.switch_times))
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    summary = result.summary()
    print(json.dumps(summary))
    if args.out:
        out = Path(args.out)
        write_trajectory_csv(result, out / "trajectory.csv")
        (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
