"""The sweep runner (experiments/sweep.py): order, failures, resume, Ray against serial.

The Ray tests start one local Ray instance with 2 CPUs for the module (about 4 s) and run a small
benchmark sweep on it; the speed-up itself is measured by ``python -m experiments.speed.sweep``,
never here.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

import pytest

from experiments.benchmark import (
    episode_units,
    evaluate_entries,
    interleaved,
    load_benchmark_config,
    main,
)
from experiments.speed.sweep import SWEEP_CONFIG, compare_records
from experiments.sweep import Backend, Unit, UnitStore, run_units, run_units_checked


def square(x: int, log: str) -> int:
    """A unit that logs each call (one line per call) and fails on negative input."""
    with open(log, "a") as fh:
        fh.write(f"{x}\n")
    if x < 0:
        raise ValueError(f"negative input {x}")
    return x * x


def _calls(log: Path) -> list[int]:
    return [int(s) for s in log.read_text().split()] if log.exists() else []


def _units(xs, log: Path) -> list[Unit]:
    return [Unit(f"x={x}", square, (x, str(log))) for x in xs]


def test_outcomes_come_back_in_unit_order_and_a_failing_unit_does_not_stop_the_rest(tmp_path):
    log = tmp_path / "calls.txt"
    out = run_units(_units([3, -1, 2], log), progress=False)
    assert [o.key for o in out] == ["x=3", "x=-1", "x=2"]
    assert [o.ok for o in out] == [True, False, True]
    assert [o.result for o in out] == [9, None, 4]
    assert out[1].error.startswith("ValueError: negative input -1")
    assert _calls(log) == [3, -1, 2]


def test_the_checked_sweep_returns_results_in_order_or_names_the_unit_that_raised(tmp_path):
    log = tmp_path / "calls.txt"
    results, report = run_units_checked(_units([3, 2], log), progress=False)
    assert results == [9, 4] and (report.units, report.failed) == (2, 0)
    store = UnitStore(tmp_path / "units.jsonl").start(False)
    with pytest.raises(RuntimeError, match=r"^1 of 3 units raised: x=-1: ValueError: negative"):
        run_units_checked(_units([3, -1, 2], log), store=store, progress=False)
    assert sorted(store.read()) == ["x=-1", "x=2", "x=3"]  # the others are kept


def test_a_resumed_sweep_recomputes_only_what_is_missing_or_failed(tmp_path):
    log, store = tmp_path / "calls.txt", UnitStore(tmp_path / "units.jsonl")
    run_units(_units([1, -1, 2], log), store=store, progress=False)
    assert _calls(log) == [1, -1, 2]
    out = run_units(_units([1, -1, 2, 4], log), store=store, progress=False)
    assert _calls(log) == [1, -1, 2, -1, 4]  # the failed unit and the new one only
    assert [o.resumed for o in out] == [True, False, True, False]
    assert [o.result for o in out] == [1, None, 4, 16]


def test_a_changed_unit_is_recomputed_and_a_line_cut_short_is_ignored(tmp_path):
    log, store = tmp_path / "calls.txt", UnitStore(tmp_path / "units.jsonl")
    run_units(_units([1, 2], log), store=store, progress=False)
    with store.path.open("a") as fh:
        fh.write('{"key": "x=5", "fingerprint": "ab", "ok": tr')  # a crash mid-write
    assert set(store.read()) == {"x=1", "x=2"}
    other = tmp_path / "other.txt"  # x=2 with another argument: another fingerprint
    out = run_units([_units([1], log)[0], _units([2], other)[0]], store=store, progress=False)
    assert _calls(log) == [1, 2] and _calls(other) == [2]
    assert [o.resumed for o in out] == [True, False]


def test_keys_must_be_unique_and_backend_arguments_are_checked(tmp_path):
    with pytest.raises(ValueError, match="unique"):
        run_units(_units([1, 1], tmp_path / "log"), progress=False)
    with pytest.raises(ValueError, match="workers must be an integer >= 1, got 0"):
        Backend(ray=True, workers=0)
    assert Backend(address="auto").ray


def test_workers_without_ray_is_a_one_line_usage_error(capsys):
    assert main(["--workers", "2", "--quick", "--out", "/tmp/unused"]) == 2
    assert "--workers needs --ray" in capsys.readouterr().err


def test_ray_backend_without_ray_installed_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(ValueError, match=r"wag_gym\[ray\]"):
        run_units(_units([1], tmp_path / "log"), Backend(ray=True), progress=False)


def test_units_are_dispatched_one_episode_of_each_entry_at_a_time():
    """Entries of 3, 1 and 2 episodes: each one's first, then the second of those that have
    one, ...; every unit exactly once."""
    units = [Unit(f"{name}{k}", square, ({"entry": {"name": name}},))
             for name, n in (("a", 3), ("b", 1), ("c", 2)) for k in range(n)]  # fmt: skip
    assert [u.key for u in interleaved(units)] == ["a0", "b0", "c0", "a1", "c1", "a2"]


@pytest.fixture(scope="module")
def quick_sweep():
    cfg = load_benchmark_config(SWEEP_CONFIG, quick=True)
    return cfg, evaluate_entries(cfg, progress=False)


def test_benchmark_units_equal_the_harness_loop_over_one_env(quick_sweep):
    """One fresh env per episode (a unit) gives the records of one env reused over the tasks."""
    from experiments.benchmark import _policy
    from wag_gym.evaluation.harness import evaluate

    cfg, (records, report) = quick_sweep
    assert report.units == len(episode_units(cfg)) == 3 and report.failed == 0
    entry = cfg["policies"][0]
    loop = evaluate(_policy(entry, None), cfg["env"], [None, *cfg["task_seeds"]],
                    physics=cfg["physics"], env_kwargs=cfg["env_kwargs"])  # fmt: skip
    assert compare_records(records, {entry["name"]: loop}) == []
    assert all(r.success for r in loop)


def test_random_policy_episodes_do_not_depend_on_the_episodes_before_them():
    from baselines.policies import RandomPolicy
    from wag_gym.evaluation.harness import evaluate

    both = evaluate(RandomPolicy(seed=3), "WholeArmGrasp-v0", [0, 1], physics="model")
    alone = evaluate(RandomPolicy(seed=3), "WholeArmGrasp-v0", [1], physics="model")
    assert compare_records({"r": both[1:]}, {"r": alone}) == []
    other = evaluate(RandomPolicy(seed=4), "WholeArmGrasp-v0", [1], physics="model")
    assert (other[0].modes, other[0].switch_times) != (alone[0].modes, alone[0].switch_times)


@pytest.fixture(scope="module")
def ray_with_this_module(ray_instance):
    """This test module is not importable on the workers: its unit functions travel by value."""
    cloudpickle = pytest.importorskip("ray.cloudpickle")
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    return ray_instance


def test_a_benchmark_dispatches_its_entries_in_turn_and_keeps_their_records(quick_sweep, tmp_path):
    """The quick sweep's entry twice under two names: the store (written in dispatch order, in
    process) alternates between them, and each name's records are the one-entry sweep's."""
    cfg, (alone, _) = quick_sweep
    (entry,) = cfg["policies"]
    twice = {**cfg, "policies": [entry, {**entry, "name": "again"}]}
    store = UnitStore(tmp_path / "units.jsonl")
    records, report = evaluate_entries(twice, store=store, progress=False)
    assert report.failed == 0
    order = [json.loads(s)["key"].split("|")[0] for s in store.path.read_text().splitlines()]
    assert order == [entry["name"], "again"] * 3
    assert compare_records({"x": records[entry["name"]]}, {"x": alone[entry["name"]]}) == []
    renamed = [dataclasses.replace(r, policy=entry["name"]) for r in records["again"]]
    assert compare_records({"x": renamed}, {"x": alone[entry["name"]]}) == []


def test_ray_sweep_gives_the_serial_records_bit_for_bit(ray_instance, quick_sweep, tmp_path):
    cfg, (serial, _) = quick_sweep
    store = UnitStore(tmp_path / "units.jsonl")
    records, report = evaluate_entries(cfg, Backend(ray=True, workers=2), store, progress=False)
    assert report.backend == "ray (2 workers)" and report.failed == 0
    assert compare_records(serial, records) == []
    # resumed from the store: nothing runs again, the records are the same
    again, rep2 = evaluate_entries(cfg, Backend(ray=True, workers=2), store, progress=False)
    assert rep2.resumed == rep2.units == 3
    assert compare_records(serial, again) == []
    lines = [json.loads(s) for s in store.path.read_text().splitlines()]
    assert len(lines) == 3 and all(d["ok"] for d in lines)


def test_ray_sweep_records_a_failing_unit_and_runs_the_rest(ray_with_this_module, tmp_path):
    log = tmp_path / "calls.txt"
    out = run_units(_units([2, -3, 5], log), Backend(ray=True, workers=2), progress=False)
    assert [o.ok for o in out] == [True, False, True] and [o.result for o in out] == [4, None, 25]
    assert "ValueError: negative input -3" in out[1].error
    assert sorted(_calls(log)) == [-3, 2, 5]
    assert ray_with_this_module.is_initialized()  # an instance the caller started stays up


def test_sweep_report_names_failures():
    from experiments.sweep import SweepReport, UnitOutcome

    rep = SweepReport.of(
        [UnitOutcome("a", True, 1, "", 1.5), UnitOutcome("b", False, None, "KeyError: 'x'\n", 0.5)],
        Backend(),
    )
    assert dataclasses.asdict(rep) == {
        "backend": "serial", "units": 2, "resumed": 0, "failed": 1, "unit_wall_time": 2.0,
        "errors": {"b": "KeyError: 'x'"},
    }  # fmt: skip
    assert rep.failure_message() == "1 of 2 units raised: b: KeyError: 'x'"
    failed = [UnitOutcome(f"u{i}", False, None, f"E{i}\ntrace", 0.0) for i in range(5)]
    many = SweepReport.of(failed, Backend())
    assert many.failure_message() == "5 of 5 units raised: u0: E0; u1: E1; u2: E2 (and 2 more)"
