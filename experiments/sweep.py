"""Independent units of an experiment, run in process or as Ray tasks, stored as they finish.

A sweep is a list of :class:`Unit` (one task of a benchmark, one draw of the reachable-set study,
one training run): a module-level function and its arguments, with a key that names it.
:func:`run_units` runs them

* **in process**, one after the other (the default), or
* as **Ray tasks** (``Backend(ray=True)``): on a local Ray instance started here
  (``ray.init(num_cpus=workers)``, the embedded default of ``--ray``), or on an existing cluster
  (``--ray-address``, e.g. ``auto`` or ``HOST:6379`` after ``ray start --head`` on one node and
  ``ray start --address HOST:6379`` on the others; the project must be installed on every node).

Whatever the backend, the number of workers and the completion order, the outcomes come back in
the units' order, and a unit's result is a function of its arguments only: every seed passes in
the arguments, never from a stream shared between units. So the records of a Ray run equal the
serial run's, bit for bit for costs and plans (wall times aside).

A unit that raises does not stop the sweep: its :class:`UnitOutcome` carries the error and the
rest continue. With a :class:`UnitStore` (a JSON-lines file), every outcome is appended as one
line the moment it arrives, and a rerun resumes: a unit whose key and fingerprint (a hash of its
function and arguments) are on disk with a result is not run again; a failed unit is. A line cut
short by a crash is ignored on reading, so nothing is written half. A progress bar counts the
completed units, the resumed ones included.

Ray is an optional extra: ``pip install "wag_gym[ray]"``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = [
    "Backend",
    "Unit",
    "UnitOutcome",
    "UnitStore",
    "SweepReport",
    "call_unit",
    "run_units_checked",
    "add_backend_arguments",
    "backend_from_args",
    "run_units",
]


@dataclass(frozen=True)
class Backend:
    """Where the units run.

    Attributes:
        ray: Run the units as Ray tasks (else in process, one after the other).
        address: An existing Ray cluster to join (``ray.init(address=...)``); None starts a local
            instance with ``workers`` CPUs.
        workers: CPUs of the local instance (None: all of the machine's); ignored with
            ``address``.
        cpus_per_unit: CPUs a unit reserves (a training run with ``n_envs`` subprocesses: n_envs).
    """

    ray: bool = False
    address: str | None = None
    workers: int | None = None
    cpus_per_unit: int = 1

    def __post_init__(self) -> None:
        if self.address is not None and not self.ray:
            object.__setattr__(self, "ray", True)
        for name in ("workers", "cpus_per_unit"):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
                raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
        if self.address is not None and (not isinstance(self.address, str) or not self.address):
            raise ValueError(f"address must be a non-empty string, got {self.address!r}")

    def describe(self) -> str:
        """A short label: ``serial``, ``ray (2 workers)``, ``ray (cluster auto)``."""
        if not self.ray:
            return "serial"
        if self.address is not None:
            return f"ray (cluster {self.address})"
        n = self.workers if self.workers is not None else os.cpu_count()
        return f"ray ({n} workers)"


@dataclass(frozen=True)
class Unit:
    """One independent piece of a sweep.

    Attributes:
        key: Unique name of the unit within the sweep (also its line's key in a store).
        fn: A module-level function (Ray pickles it by reference).
        args: Its positional arguments: JSON-like values (they are hashed into the
            fingerprint), everything the result depends on, seeds included.
    """

    key: str
    fn: Callable[..., Any]
    args: tuple = ()

    @property
    def fingerprint(self) -> str:
        """SHA-256 of the function's qualified name and the arguments' canonical JSON."""
        name = f"{self.fn.__module__}.{self.fn.__qualname__}"
        text = json.dumps([name, list(self.args)], sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()


@dataclass
class UnitOutcome:
    """What a unit gave.

    Attributes:
        key: The unit's key.
        ok: Whether it returned (else ``error`` says what it raised).
        result: Its return value (None on failure).
        error: ``"Type: message"`` and the traceback's last frames, "" when ok.
        wall_time: Its wall time where it ran [s] (a resumed outcome: the stored one).
        resumed: Read from the store rather than run.
        fingerprint: The unit's fingerprint.
    """

    key: str
    ok: bool
    result: Any = None
    error: str = ""
    wall_time: float = 0.0
    resumed: bool = False
    fingerprint: str = ""

    def line(self) -> str:
        """The outcome as one JSON line of a store (``resumed`` is not stored)."""
        d = {"key": self.key, "fingerprint": self.fingerprint, "ok": self.ok,
             "wall_time": self.wall_time, "result": self.result, "error": self.error}  # fmt: skip
        return json.dumps(d) + "\n"


class UnitStore:
    """Outcomes on disk: a JSON-lines file, one line per finished unit, appended as they arrive.

    Args:
        path: The file (created with its directory on the first outcome).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def start(self, resume: bool) -> UnitStore:
        """This store, emptied first unless ``resume`` (a run that does not resume starts
        afresh); returns itself."""
        if not resume:
            self.path.unlink(missing_ok=True)
        return self

    def read(self) -> dict[str, UnitOutcome]:
        """The stored outcomes by key, the last line of a key winning; unreadable lines (one
        cut short by a crash) are skipped."""
        out: dict[str, UnitOutcome] = {}
        if not self.path.is_file():
            return out
        with self.path.open() as fh:
            for text in fh:
                try:
                    d = json.loads(text)
                    out[d["key"]] = UnitOutcome(
                        key=d["key"], ok=bool(d["ok"]), result=d.get("result"),
                        error=d.get("error", ""), wall_time=float(d.get("wall_time", 0.0)),
                        resumed=True, fingerprint=d.get("fingerprint", ""),
                    )  # fmt: skip
                except (ValueError, KeyError, TypeError):
                    continue
        return out

    def append(self, outcome: UnitOutcome) -> None:
        """Append one outcome as a single write, flushed and synced to disk."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self.path.open("a") as fh:
            fh.write(outcome.line())
            fh.flush()
            os.fsync(fh.fileno())

    def rewrite(self, outcomes: Sequence[UnitOutcome]) -> None:
        """Replace the file by exactly ``outcomes`` (one line each), atomically."""
        tmp = self.path.with_name(self.path.name + ".tmp")
        with tmp.open("w") as fh:
            fh.writelines(o.line() for o in outcomes)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, self.path)


def call_unit(fn: Callable[..., Any], args: tuple) -> tuple[bool, Any, str, float]:
    """Run ``fn(*args)``: ``(ok, result, error, wall time)``; an exception becomes the error."""
    t0 = time.perf_counter()
    try:
        result = fn(*args)
    except Exception as exc:  # noqa: BLE001 - a failing unit is recorded, the sweep goes on
        frames = "".join(traceback.format_tb(exc.__traceback__)[-3:])
        error = f"{type(exc).__name__}: {exc}\n{frames}"
        return False, None, error, time.perf_counter() - t0
    return True, result, "", time.perf_counter() - t0


def _ray_outcomes(units: list[Unit], backend: Backend, done: Callable[[UnitOutcome], None]):
    """Run ``units`` as Ray tasks, calling ``done`` in completion order."""
    try:
        import ray
    except ImportError:
        raise ValueError(
            'the Ray backend needs Ray: pip install "wag_gym[ray]" (or run without --ray)'
        ) from None
    started_here = not ray.is_initialized()
    if started_here:
        kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
        if backend.address is not None:
            kwargs["address"] = backend.address
        else:
            kwargs["num_cpus"] = backend.workers
        try:
            ray.init(**kwargs)
        except Exception as exc:  # noqa: BLE001 - Ray raises ConnectionError, RuntimeError, ...
            first = (str(exc).splitlines() or [type(exc).__name__])[0]
            where = f"join the Ray cluster at {backend.address!r}" if backend.address else (
                "start a local Ray instance")  # fmt: skip
            raise ValueError(
                f"cannot {where} ({type(exc).__name__}: {first}); start one with 'ray start "
                "--head' on the head node, and where it uses token authentication set "
                "RAY_AUTH_MODE=token with its token (ray get-auth-token) here too"
            ) from None
    try:
        remote = ray.remote(num_cpus=backend.cpus_per_unit, max_retries=0)(call_unit)
        pending = {remote.remote(u.fn, u.args): u for u in units}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                unit = pending.pop(ref)
                try:
                    ok, result, error, wall = ray.get(ref)
                except Exception as exc:  # noqa: BLE001 - a worker that died: the unit failed
                    ok, result, error, wall = False, None, f"{type(exc).__name__}: {exc}", 0.0
                done(UnitOutcome(unit.key, ok, result, error, wall, False, unit.fingerprint))
    finally:
        if started_here:
            ray.shutdown()


def run_units(
    units: Sequence[Unit],
    backend: Backend | None = None,
    store: UnitStore | None = None,
    desc: str = "sweep",
    progress: bool = True,
    on_outcome: Callable[[UnitOutcome], None] | None = None,
) -> list[UnitOutcome]:
    """Run the units that are not complete in ``store`` and return every unit's outcome.

    Args:
        units: The sweep (keys unique).
        backend: Where to run them (default in process).
        store: Resume from it and append every new outcome to it (None: keep nothing).
        desc: The progress bar's label.
        progress: Show a progress bar over the completed units (on stderr).
        on_outcome: Called with each new outcome as it arrives (completion order).

    Returns:
        One :class:`UnitOutcome` per unit, in the order of ``units``.

    Raises:
        ValueError: for duplicate keys, or ``--ray`` without Ray installed.
    """
    from tqdm import tqdm

    backend = backend or Backend()
    keys = [u.key for u in units]
    if len(set(keys)) != len(keys):
        dup = sorted({k for k in keys if keys.count(k) > 1})
        raise ValueError(f"unit keys must be unique, repeated: {dup[:5]}")
    stored = store.read() if store is not None else {}
    outcomes: dict[str, UnitOutcome] = {}
    for u in units:
        old = stored.get(u.key)
        if old is not None and old.ok and old.fingerprint == u.fingerprint:
            outcomes[u.key] = old
    todo = [u for u in units if u.key not in outcomes]
    with tqdm(total=len(units), initial=len(outcomes), desc=desc, unit="unit",
              file=sys.stderr, disable=not progress) as bar:  # fmt: skip
        failed = 0

        def done(outcome: UnitOutcome) -> None:
            nonlocal failed
            outcomes[outcome.key] = outcome
            if store is not None:
                store.append(outcome)
            if on_outcome is not None:
                on_outcome(outcome)
            failed += not outcome.ok
            if failed:
                bar.set_postfix_str(f"{failed} failed")
            bar.update(1)

        if backend.ray and todo:
            _ray_outcomes(todo, backend, done)
        else:
            for u in todo:
                ok, result, error, wall = call_unit(u.fn, u.args)
                done(UnitOutcome(u.key, ok, result, error, wall, False, u.fingerprint))
    return [outcomes[k] for k in keys]


@dataclass
class SweepReport:
    """Counts of a finished sweep, for a summary's metadata.

    Attributes:
        backend: :meth:`Backend.describe`.
        units: Units in the sweep.
        resumed: Outcomes read from the store.
        failed: Units that raised (their keys and first error lines in ``errors``).
        unit_wall_time: Sum of the units' own wall times (resumed ones: as stored) [s].
    """

    backend: str
    units: int
    resumed: int
    failed: int
    unit_wall_time: float
    errors: dict[str, str] = field(default_factory=dict)

    @classmethod
    def of(cls, outcomes: Sequence[UnitOutcome], backend: Backend) -> SweepReport:
        """The report of ``outcomes``."""
        bad = [o for o in outcomes if not o.ok]
        return cls(
            backend=backend.describe(),
            units=len(outcomes),
            resumed=sum(o.resumed for o in outcomes),
            failed=len(bad),
            unit_wall_time=float(sum(o.wall_time for o in outcomes)),
            errors={o.key: o.error.splitlines()[0] if o.error else "" for o in bad},
        )

    def failure_message(self, shown: int = 3) -> str:
        """One line naming how many units raised and the first ``shown`` of them."""
        first = "; ".join(f"{k}: {e}" for k, e in list(self.errors.items())[:shown])
        more = f" (and {self.failed - shown} more)" if self.failed > shown else ""
        return f"{self.failed} of {self.units} units raised: {first}{more}"


def run_units_checked(
    units: Sequence[Unit],
    backend: Backend | None = None,
    store: UnitStore | None = None,
    desc: str = "sweep",
    progress: bool = True,
) -> tuple[list[Any], SweepReport]:
    """:func:`run_units` for a script that needs every unit: their results in the order of
    ``units`` and the sweep's :class:`SweepReport`.

    Raises:
        RuntimeError: if a unit raised (:meth:`SweepReport.failure_message`; the others are in
            ``store``).
    """
    backend = backend or Backend()
    outcomes = run_units(units, backend, store, desc=desc, progress=progress)
    report = SweepReport.of(outcomes, backend)
    if report.failed:
        raise RuntimeError(report.failure_message())
    return [o.result for o in outcomes], report


def add_backend_arguments(parser: argparse.ArgumentParser, store: str | None = None) -> None:
    """Add ``--ray``, ``--ray-address`` and ``--workers`` to a command line, and ``--resume``
    when the command keeps a :class:`UnitStore` (``store``: where, for the help text)."""
    from wag_gym.cli import integer_at_least

    if store is not None:
        parser.add_argument(
            "--resume",
            action="store_true",
            help=f"keep the units already in {store} whose unit is unchanged (after a crash or an "
            "interrupted run; delete the file after changing the code)",
        )
    g = parser.add_argument_group("where the units run (default: in process, one by one)")
    g.add_argument("--ray", action="store_true", help="run the units as Ray tasks on a local "
                   "Ray instance (pip install 'wag_gym[ray]')")  # fmt: skip
    g.add_argument("--ray-address", default=None, metavar="ADDR",
                   help="join an existing Ray cluster (e.g. auto, or HOST:6379 after "
                   "'ray start --head'); implies --ray")  # fmt: skip
    g.add_argument("--workers", type=integer_at_least(1), default=None,
                   help="CPUs of the local Ray instance (default: all)")  # fmt: skip


def backend_from_args(args: argparse.Namespace, cpus_per_unit: int = 1) -> Backend:
    """The :class:`Backend` of the options :func:`add_backend_arguments` added."""
    from wag_gym.cli import UsageError

    if args.workers is not None and not (args.ray or args.ray_address):
        raise UsageError("--workers needs --ray (the in-process default runs one unit at a time)")
    return Backend(
        ray=bool(args.ray or args.ray_address),
        address=args.ray_address,
        workers=args.workers,
        cpus_per_unit=cpus_per_unit,
    )
