"""The wide task family and the reachable-set study (issue 14, item 5)."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from experiments import reachable_set as rs
from wag_gym.envs.task_family import (
    RANGES,
    WIDE_RANGES,
    _draw,
    sample_wide_task,
    seeded_task,
    seeded_wide_task,
)
from wag_gym.evaluation.config import load_config
from wag_gym.grasp import admissible_grasps, initial_grasp


def _cfg(**changes) -> dict:
    cfg = load_config(rs.REACHABLE_CONFIG, rs.CONFIG_KEYS, quick=True)
    cfg.update(changes)
    return rs._check_config(cfg)


def test_wide_family_is_a_pure_function_of_the_seed_and_within_its_ranges():
    for seed in (0, 1, 2):
        a = sample_wide_task(np.random.default_rng([0x31DE, seed]))
        b = sample_wide_task(np.random.default_rng([0x31DE, seed]))
        assert a.task == b.task and a.discarded == b.discarded
        np.testing.assert_array_equal(a.grasp.theta, b.grasp.theta)
        assert seeded_wide_task(seed).task == a.task
        f = rs._task_fields(a)
        for key, (lo, hi) in WIDE_RANGES.items():
            assert lo - 1e-12 <= f[key] <= hi + 1e-12, (seed, key, f[key])
    tasks = {seeded_wide_task(s).task for s in (0, 1, 2)}
    assert len(tasks) == 3  # different seeds, different tasks


def test_wide_ranges_widen_todays_and_todays_family_is_unchanged():
    assert set(WIDE_RANGES) == set(RANGES)
    for key, (lo, hi) in RANGES.items():
        wlo, whi = WIDE_RANGES[key]
        if key != "z_goal_clearance":  # goals nearer the palm: a narrower, smaller clearance
            assert wlo <= lo and whi >= hi
    assert WIDE_RANGES["phi_goal_deg"] == (-45.0, 45.0)
    assert WIDE_RANGES["x_goal"] == (-0.05, 0.05)
    assert WIDE_RANGES["mu"] == (0.1, 0.4)
    # today's draw consumes the same stream as before (RANGES by default) ...
    assert _draw(np.random.default_rng(7)) == _draw(np.random.default_rng(7), RANGES)
    # ... and today's family still keeps only rolling-solvable draws
    task, grasp = seeded_task(0)
    assert grasp.rolling_reach == task.t_goal


def test_admissible_grasps_are_ranked_and_contain_the_derived_grasp():
    draw = seeded_wide_task(0)
    cands = admissible_grasps(draw.task)
    costs = [c.static_cost for c in cands]
    assert costs == sorted(costs)
    assert len(cands) == initial_grasp(draw.task).n_candidates
    assert any(np.array_equal(c.theta, draw.grasp.theta) for c in cands)
    for c in cands[:5]:
        assert math.isclose(c.static_cost, float(c.static_torque @ c.static_torque))
    kept = rs.diverse_grasps(draw.grasp.theta, cands, 4, 0.1)
    np.testing.assert_array_equal(kept[0].theta, draw.grasp.theta)
    assert 1 <= len(kept) <= 5
    for i in range(len(kept)):
        for j in range(i):
            assert np.max(np.abs(kept[i].theta - kept[j].theta)) > 0.1


def test_wide_family_is_not_filtered_by_rolling_solvability():
    cfg = _cfg()
    unsolved = []
    for seed in (0, 1, 2):
        draw = seeded_wide_task(seed)
        ctx = {"task": draw.task, "draw": draw, "grasps": [draw.grasp]}
        r = rs._rolling_1(ctx, cfg)
        if not r.solved:
            unsolved.append(seed)
            f = r.failure
            assert f is not None and f["code"] != 0 and 0.0 <= f["progress"] <= 1.0
            assert 0.0 <= f["time"] <= draw.task.t_goal
    assert unsolved, "every draw was rolling-solvable: the family would be filtered"


def test_capability_registry_lists_every_lever_in_order():
    keys = [c.key for c in rs.CAPABILITIES]
    assert keys == [
        "rolling_1", "rolling_grasps", "modes", "modes_grasps",
        "event_decisions", "redundancy", "switch_on_move", "regrasp",
    ]  # fmt: skip
    assert all(c.run is not None for c in rs.CAPABILITIES)


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reach")
    assert rs.main(["--quick", "--out", str(out), "--no-progress"]) == 0
    return out


def test_quick_cli_writes_its_files_and_is_monotone(quick_run):
    out = quick_run
    for name in ("table.md", "records.csv", "summary.json", "records.jsonl", "goal_poses.png"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    s = json.loads((out / "summary.json").read_text())
    assert s["n_draws"] == 3 and s["machine"]["cpus"] >= 1 and s["wall_time"] > 0
    rows = list(csv.DictReader((out / "records.csv").open()))
    assert len(rows) == 3
    n_solved_i = 0
    for r in rows:
        if r["rolling_1_solved"] == "1":
            n_solved_i += 1
            assert r["rolling_grasps_solved"] == "1" and r["modes_solved"] == "1"
        if r["modes_solved"] == "1":
            assert r["modes_grasps_solved"] == "1"  # the derived grasp is the first tried
        levers = ["rolling_1", "rolling_grasps", "modes", "modes_grasps",
                  "event_decisions", "redundancy", "switch_on_move", "regrasp"]  # fmt: skip
        for k in levers:
            if r[f"{k}_solved"] == "0":
                assert r[f"{k}_failure"], (k, r)  # an unsolved lever names its failure
        for prev, k in zip(levers[3:], levers[4:]):  # (iv)-(vii) each extend the previous lever
            if r[f"{prev}_solved"] == "1":
                assert r[f"{k}_solved"] == "1" and r[f"{k}_evaluations"] == "0"
            else:  # searched on the env's decisions: it spent evaluations
                assert int(r[f"{k}_evaluations"]) > 0
    assert n_solved_i >= 1  # the quick draws include a solved one, so the check is not vacuous
    table = (out / "table.md").read_text()
    assert "not yet implemented" not in table
    assert s["monotone"] == {
        "rolling_1 within rolling_grasps": True,
        "rolling_1 within modes": True,
    }


def test_quick_cli_resumes_from_its_records(quick_run, tmp_path):
    out = tmp_path / "again"
    out.mkdir()
    (out / "records.jsonl").write_text((quick_run / "records.jsonl").read_text())
    assert rs.main(["--quick", "--out", str(out), "--no-progress"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["resumed"] == 3
    a = (quick_run / "records.csv").read_text()
    assert (out / "records.csv").read_text() == a


def _without_wall_times(value):
    if isinstance(value, dict):
        times = ("wall_time", "draw_time")
        return {k: _without_wall_times(v) for k, v in value.items() if k not in times}
    if isinstance(value, list):
        return [_without_wall_times(v) for v in value]
    return value


def test_quick_study_on_ray_gives_the_serial_records(quick_run, tmp_path, ray_instance):
    out = tmp_path / "ray"
    assert rs.main(["--quick", "--out", str(out), "--no-progress", "--ray"]) == 0
    serial = rs.read_records(quick_run / "records.jsonl")
    on_ray = rs.read_records(out / "records.jsonl")
    assert [r["seed"] for r in on_ray] == [r["seed"] for r in serial]
    assert _without_wall_times(on_ray) == _without_wall_times(serial)
    assert "ray (" in (out / "table.md").read_text()


def test_a_record_without_a_lever_is_completed_with_that_lever_only(quick_run, tmp_path):
    """A record written before (vii) existed: only (vii) runs, the earlier levers are kept and
    the record ends exactly as a fresh run's (its wall time aside)."""
    out = tmp_path / "partial"
    out.mkdir()
    full = [json.loads(line) for line in (quick_run / "records.jsonl").read_text().splitlines()]
    partial = []
    for rec in full:
        rec = json.loads(json.dumps(rec))
        del rec["levers"]["regrasp"]
        rec["levers"]["switch_on_move"]["wall_time"] = -1.0  # kept, never recomputed
        partial.append(rec)
    (out / "records.jsonl").write_text("".join(json.dumps(r) + "\n" for r in partial))
    assert rs.main(["--quick", "--out", str(out), "--no-progress"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["resumed"] == 0 and "3 completed with their missing levers" in s["resumed_note"]
    last = {}
    for line in (out / "records.jsonl").read_text().splitlines():
        rec = json.loads(line)
        last[rec["seed"]] = rec
    for rec in full:
        new = last[rec["seed"]]
        assert new["levers"]["switch_on_move"]["wall_time"] == -1.0
        for key in ("solved", "failure", "plan", "n_evaluations", "complete"):
            assert new["levers"]["regrasp"][key] == rec["levers"]["regrasp"][key], key


@pytest.mark.parametrize(
    "text, words",
    [
        ("n_draws: 3\nbogus: 1\n", "unknown keys"),
        ("{}\n", "missing key"),
        ("[1, 2]\n", "must be a mapping"),
    ],
)
def test_bad_config_gives_one_line_error(tmp_path, capsys, text, words):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    assert rs.main(["--config", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and words in err and len(err.splitlines()) == 1


def test_bad_config_value_gives_one_line_error(tmp_path, capsys):
    text = rs.REACHABLE_CONFIG.read_text().replace("grasp_delta: 0.1", "grasp_delta: -1")
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    assert rs.main(["--config", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "grasp_delta must be a positive number" in err and len(err.splitlines()) == 1


def test_exhaustive_search_options_filter_stop_and_observe():
    from baselines.policies import exhaustive_search
    from wag_gym.task import DEFAULT_TASK

    theta = initial_grasp(DEFAULT_TASK).theta
    full = exhaustive_search(DEFAULT_TASK, theta, grid=0.5, torque_limit=30.0)
    seen = []
    first = exhaustive_search(
        DEFAULT_TASK,
        theta,
        grid=0.5,
        torque_limit=30.0,
        first_found=True,
        observer=lambda *a: seen.append(a),
    )
    assert full.found and first.found and first.complete
    assert first.n_evaluations <= full.n_evaluations and first.cost >= full.cost
    # the observer sees every solved segment and every pre-check rejection
    assert sum(a[3] is not None for a in seen) == first.n_evaluations
    assert sum(a[3] is None for a in seen) == first.n_precheck_rejects
    sliding = exhaustive_search(
        DEFAULT_TASK, theta, grid=0.5, mode_filter=lambda m: m.n_sliding > 0, max_evaluations=50
    )
    assert all("S" in m for m in sliding.modes)
    assert sliding.n_prechecks > 0
