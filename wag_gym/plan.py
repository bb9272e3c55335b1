"""Evaluate a hybrid plan (modes and switching times) on a task, from Python or the command line.

A *hybrid plan* is the paper's section-4 object: a contact mode per segment and the switching
times between them, on the rest-to-rest segments of the nominal trajectory (eq. 29-30).
:func:`evaluate_plan` solves the inverse problem (section 4.3) segment after segment.

Command line::

    python -m wag_gym.plan --modes -R-R,-R-S --switch-times 1.0 [--task FILE] [--out DIR]

prints a one-line JSON summary (feasible, cost, first failure, contact events) and, with
``--out``, writes ``trajectory.csv`` (one row per instant, :mod:`wag_gym.export`) and
``summary.json``. Mode strings may begin with ``-``: both ``--modes=-R-R`` and ``--modes -R-R``
work. ``--task`` names a JSON or YAML file of :class:`~wag_gym.task.TaskParams` fields that
override the defaults (the paper's task). Bad arguments print a one-line error and exit with
status 2.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
from pathlib import Path

import numpy as np

from wag_gym.cli import ArgumentParser, report, writable_dir
from wag_gym.export import write_trajectory_csv
from wag_gym.failures import FailureCode
from wag_gym.grasp import initial_grasp
from wag_gym.mechanics.inverse import (
    Failure,
    PlanResult,
    SolverSettings,
    check_state,
    concatenate_results,
    solve_segment,
)
from wag_gym.modes import ContactMode
from wag_gym.task import DEFAULT_TASK, TaskParams

__all__ = ["validate_plan", "evaluate_plan", "load_task", "main"]


def validate_plan(
    task: TaskParams, modes, switch_times
) -> tuple[tuple[ContactMode, ...], tuple[float, ...]]:
    """Check a plan's shape: one more mode than switching times, times increasing in (0, t_goal).

    Raises:
        ValueError: naming the bad value.
    """
    if isinstance(modes, (str, ContactMode)):
        modes = [modes]
    modes = tuple(ContactMode.parse(m) for m in modes)
    try:
        times = tuple(float(t) for t in switch_times)
    except (TypeError, ValueError):
        raise ValueError(f"switching times must be numbers, got {switch_times!r}") from None
    if len(modes) != len(times) + 1:
        raise ValueError(
            f"a plan needs one more mode than switching times: got {len(modes)} modes and "
            f"{len(times)} switching times"
        )
    grid = (0.0, *times, task.t_goal)
    for t in times:
        if not math.isfinite(t):
            raise ValueError(f"switching time {t} is not finite")
    for a, b in zip(grid, grid[1:]):
        if not b > a:
            raise ValueError(
                f"switching times must increase strictly within (0, t_goal={task.t_goal}); "
                f"got {list(times)}"
            )
    return modes, times


def evaluate_plan(
    task: TaskParams,
    modes,
    switch_times=(),
    theta0: np.ndarray | None = None,
    settings: SolverSettings | None = None,
    engine: str = "compiled",
    solver: str = "daqp",
) -> PlanResult:
    """Evaluate a whole hybrid plan: a mode per segment and the switching times between them.

    Segments are ``[0, t_1], [t_1, t_2], ..., [t_N, t_goal]`` on the nominal trajectory; the hand
    state carries over from one segment to the next; contact events persist ("contacts never
    break"). A mode must name exactly the links in contact at its segment's start, else the plan
    fails there with "mode inconsistent with the contacts present" (the first mode is checked
    against the task's initial contacts up front and raises instead).

    Args:
        task: Task parameters.
        modes: Sequence of modes (strings such as ``"-R-R"`` or :class:`ContactMode`).
        switch_times: Increasing switching times in ``(0, t_goal)``, one fewer than modes.
        theta0: Initial joint angles; default :func:`wag_gym.grasp.initial_grasp`.
        settings: Solver settings.
        engine: ``"compiled"`` or ``"reference"`` (see :func:`solve_segment`).
        solver: qpsolvers solver of the reference engine.

    Returns:
        The plan's :class:`PlanResult`; ``feasible`` tells whether it reached ``t_goal``.

    Raises:
        ValueError: for a malformed plan or a first mode that does not match the initial
            contacts.
    """
    modes, times = validate_plan(task, modes, switch_times)
    if modes[0].contacts != tuple(task.initial_contacts):
        raise ValueError(
            f"mode {modes[0]} is inconsistent with the contacts present at t=0 (links "
            f"{list(task.initial_contacts)} touch the object)"
        )
    if theta0 is None:
        theta0 = initial_grasp(task).theta
    theta = check_state("theta0", theta0, 4)
    theta_dot = np.zeros(4)
    grid = (0.0, *times, task.t_goal)
    parts: list[PlanResult] = []
    contacts = tuple(task.initial_contacts)
    names = tuple(str(m) for m in modes)
    for j, mode in enumerate(modes):
        if mode.contacts != contacts:
            failure = Failure(
                time=grid[j],
                segment=j,
                link=None,
                code=FailureCode.INCONSISTENT_MODE,
                condition=FailureCode.INCONSISTENT_MODE.describe(),
                value=None,
            )
            last = parts[-1]
            parts[-1] = dataclasses.replace(last, failure=failure, feasible=False)
            break
        seg = solve_segment(
            task,
            mode,
            grid[j],
            grid[j + 1],
            theta,
            theta_dot,
            settings,
            segment_index=j,
            engine=engine,
            solver=solver,
        )
        parts.append(seg)
        if not seg.feasible:
            break
        theta, theta_dot = seg.theta[-1], seg.theta_dot[-1]
        contacts = ContactMode(seg.modes[-1]).contacts
    return concatenate_results(parts, names, times)


def load_task(spec: str | None) -> TaskParams:
    """The default task, or the defaults overridden by a JSON/YAML file of TaskParams fields.

    Raises:
        ValueError: for a missing, unreadable or malformed file, unknown fields or bad values.
    """
    if spec in (None, "", "default"):
        return DEFAULT_TASK
    path = Path(spec)
    if not path.is_file():
        raise ValueError(f"--task {spec!r}: no such file (expected 'default' or a JSON/YAML file)")
    try:
        text = path.read_text()
        if path.suffix in (".yaml", ".yml"):
            import yaml

            data = yaml.safe_load(text)
        else:
            data = json.loads(text)
    except OSError as exc:
        raise ValueError(f"--task {spec!r}: cannot read it ({exc.strerror or exc})") from None
    except Exception as exc:  # noqa: BLE001 - yaml.YAMLError or json.JSONDecodeError
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(f"--task {spec!r}: not valid JSON/YAML ({first})") from None
    if not isinstance(data, dict):
        raise ValueError(f"--task {spec!r}: expected a mapping of TaskParams fields")
    fields = set(TaskParams.__dataclass_fields__)
    unknown = set(data) - fields
    if unknown:
        raise ValueError(
            f"--task {spec!r}: unknown fields {sorted(unknown)}; known: {sorted(fields)}"
        )
    try:
        return DEFAULT_TASK.replace(**data)
    except TypeError as exc:
        raise ValueError(f"--task {spec!r}: {exc}") from None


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


def parser() -> ArgumentParser:
    """The command line's parser (see the module docstring)."""
    p = ArgumentParser(
        prog="python -m wag_gym.plan",
        description="Evaluate a hybrid plan (contact modes and switching times) on a task with "
        "the analytic model and print a JSON summary.",
    )
    p.add_argument(
        "--modes",
        required=True,
        help="comma-separated contact modes, one per segment, e.g. -R-R,-S-R (four characters "
        "per mode: '-' free, 'R' rolling, 'S' sliding for f1l1, f1l2, f2l1, f2l2; the paper's "
        "R1R2 form is accepted)",
    )
    p.add_argument(
        "--switch-times",
        default="",
        help="comma-separated switching times [s], one fewer than modes, increasing in (0, t_goal)",
    )
    p.add_argument(
        "--task",
        default="default",
        help="'default' (the paper's section-5 task) or a JSON/YAML file of TaskParams fields "
        "that override it",
    )
    p.add_argument(
        "--out", default=None, help="directory for trajectory.csv and summary.json (optional)"
    )
    return p


def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = parser().parse_args(_join_dash_values(argv, ("--modes", "--switch-times")))
        task = load_task(args.task)
        out = None if args.out is None else writable_dir(args.out)
        modes = [m for m in args.modes.split(",")]
        result = evaluate_plan(task, modes, _parse_times(args.switch_times))
        summary = result.summary()
        if out is not None:
            write_trajectory_csv(result, out / "trajectory.csv")
            (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    except (ValueError, OSError) as exc:
        return report(exc)
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
