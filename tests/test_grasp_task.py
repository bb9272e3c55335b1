"""Task parameters, the initial-grasp procedure and the plan CLI."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import wag_gym as wg
from wag_gym.export import trajectory_columns
from wag_gym.grasp import required_friction
from wag_gym.mechanics.contact import N_FIELDS, capsule_gap, contact_kinematics
from wag_gym.plan import main as plan_main


def test_default_task_is_the_papers(task):
    assert task.link_length == 0.30 and task.link_mass == 0.5 and task.link_inertia == 1.67e-3
    assert task.semi_axes == (0.185, 0.15) and task.object_mass == 3.0 and task.mu == 0.2
    # the object's inertia is m (a^2 + b^2) / 4 (docs/modeling.md §2)
    assert task.object_inertia == pytest.approx(3.0 * (0.185**2 + 0.15**2) / 4, rel=2e-3)
    assert task.q_start == pytest.approx((0.0, 0.30, np.radians(20)))
    assert task.q_goal == (0.0, 0.15, 0.0) and task.t_goal == 2.0
    assert np.allclose(task.finger_bases, [[-0.1, 0.0], [0.1, 0.0]])
    assert task.gravity == (0.0, 9.81)  # away from the palm


@pytest.mark.parametrize(
    "field, value, match",
    [
        ("mu", -0.1, "mu must be >= 0"),
        ("link_length", 0.0, "link_length must be > 0"),
        ("object_mass", float("nan"), "object_mass must be finite"),
        ("semi_axes", (0.1,), "semi_axes must be a sequence of 2"),
        ("gravity", (0.0, np.inf), "gravity must be finite"),
        ("q_start", "abc", "q_start must be a sequence of 3"),
        ("dt", 0.5, "dt=0.5 must be at most"),
        ("initial_contacts", (1, 7), "initial_contacts"),
        ("link_com", 0.5, "link_com must lie in"),
    ],
)
def test_bad_task_parameters_are_named(task, field, value, match):
    with pytest.raises(ValueError, match=match):
        task.replace(**{field: value})


def test_task_is_frozen_and_hashable(task):
    with pytest.raises(AttributeError):
        task.mu = 0.3
    assert hash(task) == hash(wg.TaskParams())


def test_initial_grasp_properties(task, grasp):
    p = task.packed()
    q = np.asarray(task.q_start)
    rec = np.zeros(N_FIELDS)
    for k in range(4):
        contact_kinematics(p, q, np.zeros(3), grasp.theta, np.zeros(4), k, rec)
        gap = capsule_gap(p, q, grasp.theta, k, rec)
        if k in (1, 3):
            assert abs(gap) < 1e-9  # the second links touch
        else:
            assert gap >= 0.005  # the first links clear by the procedure's clearance
    assert grasp.mu_required <= task.mu / 1.25
    assert required_friction(task, grasp.theta) == pytest.approx(grasp.mu_required)
    assert wg.check_feasibility(task, q, grasp.theta, "-R-R").feasible
    assert grasp.rolling_reach == task.t_goal
    # static equilibrium: the grasp's torques hold the object at rest (eq. 12-13 at rest)
    r = wg.solve_segment(task, "-R-R", 0.0, 0.01, grasp.theta)
    assert np.allclose(r.tau[0], grasp.static_torque, atol=1e-9)


def test_initial_grasp_is_reproducible_and_reusable(task, grasp):
    wg.initial_grasp.cache_clear()
    again = wg.initial_grasp(task)
    assert np.array_equal(again.theta, grasp.theta)
    other = wg.initial_grasp(task.replace(semi_axes=(0.17, 0.14), mu=0.3))
    assert not np.allclose(other.theta, grasp.theta)
    assert other.mu_required <= 0.3 / 1.25


def test_initial_grasp_reports_impossible_tasks(task):
    with pytest.raises(ValueError, match="no admissible initial grasp"):
        wg.initial_grasp(task.replace(mu=0.0))


def test_plan_cli_writes_files_and_accepts_dash_modes(tmp_path, capsys):
    assert plan_main(["--modes", "-R-R,-R-S", "--switch-times", "1.0", "--out", str(tmp_path)]) == 0
    summary = json.loads(capsys.readouterr().out.strip())
    assert summary["feasible"] and summary["events"][0]["mode_after"] == "-RSS"
    header = (tmp_path / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header == trajectory_columns()
    rows = (tmp_path / "trajectory.csv").read_text().splitlines()[1:]
    assert len(rows) == 2002  # both ends of the switch are kept
    assert json.loads((tmp_path / "summary.json").read_text())["cost"] == summary["cost"]
    assert plan_main(["--modes=-R-R"]) == 0
    assert json.loads(capsys.readouterr().out)["feasible"]


@pytest.mark.parametrize(
    "args, match",
    [
        (["--modes", "-R-X"], "malformed contact mode"),
        (["--modes", "-R-R,-R-R", "--switch-times", "2.5"], "increase strictly"),
        (["--modes", "RR-R"], "inconsistent"),
        (["--modes", "-R-R", "--switch-times", "a"], "comma-separated numbers"),
        (["--modes", "-R-R", "--task", "/nonexistent.json"], "no such file"),
        ([], "required"),
    ],
)
def test_plan_cli_bad_arguments(args, match, capsys):
    assert plan_main(args) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1 and "Traceback" not in err


def test_plan_cli_task_file_and_subprocess(tmp_path):
    spec = tmp_path / "task.json"
    spec.write_text(json.dumps({"mu": 0.3}))
    out = subprocess.run(
        [sys.executable, "-m", "wag_gym.plan", "--modes", "-R-R", "--task", str(spec)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["feasible"] in (True, False)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"frobnicate": 1}))
    out = subprocess.run(
        [sys.executable, "-m", "wag_gym.plan", "--modes", "-R-R", "--task", str(bad)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode == 2 and "unknown fields ['frobnicate']" in out.stderr
