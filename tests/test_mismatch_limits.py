"""What limits the closed loop under mismatch (experiments/mismatch_limits.py, issue 10)."""

from __future__ import annotations

import csv
import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import wag_gym  # noqa: F401
from baselines.policies import make_policy
from experiments.mismatch_limits import (
    _compare,
    bound_episode,
    execution_episode,
    failure_kind,
    main,
    plant_model_task,
)
from wag_gym.envs.mismatch import PlantDraw
from wag_gym.envs.task_family import dexterous_task
from wag_gym.evaluation.harness import evaluate

PLANT = PlantDraw(1.12, 0.9, 0.8, 0.0015, (0.01, 0.02, 0.03, 0.04), 0.02, 0.05, 7)
VARIANTS = [
    {"name": "nominal", "fields": []},
    {"name": "plant", "fields": ["object_mass", "object_inertia", "mu"]},
]


@pytest.mark.parametrize(
    "fields",
    [[], ["mu"], ["object_mass", "object_inertia"], ["object_mass", "object_inertia", "mu"]],
)
def test_plant_model_task_takes_exactly_the_named_fields(fields):
    task, _ = dexterous_task(0)
    task = task.replace(link_mu=(0.2, 0.3, 0.25, 0.35))
    drawn = PLANT.plant_task(task)
    model = plant_model_task(task, PLANT, fields)
    for f in dataclasses.fields(task):
        want = getattr(drawn if f.name in fields else task, f.name)
        if f.name == "link_mu":
            want = drawn.link_mu if "mu" in fields else task.link_mu
        assert np.array_equal(np.asarray(getattr(model, f.name)), np.asarray(want)), f.name
    assert model.link_radius == task.link_radius != drawn.link_radius
    if "mu" in fields:
        assert model.mu == pytest.approx(0.8 * task.mu)
        assert model.link_mu == pytest.approx(tuple(0.8 * v for v in task.link_mu))


def test_plant_model_task_rejects_a_field_it_cannot_take():
    task, _ = dexterous_task(0)
    with pytest.raises(ValueError, match=r"variant fields must be among .*\['link_radius'\]"):
        plant_model_task(task, PLANT, ["mu", "link_radius"])


def test_bound_episode_searches_the_harness_plant_and_is_a_function_of_its_spec():
    spec = {
        "env": "WholeArmGraspDexterousMismatch-v0",
        "task_seed": 4,
        "env_seed": 5000,
        "grid": 0.25,
        "max_evaluations": 40,
        "null_levels": [0.0],
        "variants": VARIANTS,
    }
    a, b = bound_episode(spec), bound_episode(spec)
    for r in (a, b):
        for v in r["variants"].values():
            v.pop("wall_time")
    assert a == b
    env = gym.make("WholeArmGraspDexterousMismatch-v0").unwrapped  # PyBullet, as the tables run
    env.reset(seed=5000, options={"task_seed": 4})
    assert a["plant"] == env.plant.as_dict() and a["task"] == "seed:4"
    env.close()
    assert a["variants"]["nominal"]["found"]  # a tier task: the tier's own check
    for v in a["variants"].values():
        assert v["n_evaluations"] <= 40 and (v["found"] or v["failure"]["name"])


def test_bound_episode_needs_a_mismatch_env():
    spec = {
        "env": "WholeArmGraspDexterous-v0",
        "task_seed": 4,
        "env_seed": 0,
        "grid": 0.25,
        "max_evaluations": 5,
        "null_levels": [0.0],
        "variants": VARIANTS,
    }
    with pytest.raises(ValueError, match="has no model-plant mismatch"):
        bound_episode(spec)


def test_policies_success_is_counted_over_the_admitted_episodes(tmp_path):
    records = [
        {"task": "seed:1", "env_seed": 2000, "variants": {"plant": {"found": True}}},
        {"task": "seed:1", "env_seed": 2001, "variants": {"plant": {"found": False}}},
        {"task": "default", "env_seed": 0, "variants": {"plant": {"found": True}}},
    ]
    path = tmp_path / "records.csv"
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["policy", "task", "env_seed", "success"])
        w.writerows(
            [
                ["a", "seed:1", 2000, True],
                ["a", "seed:1", 2001, True],
                ["a", "default", 0, False],
                ["a", "seed:9", 10000, True],
                ["b", "seed:1", 2001, False],
            ]
        )
    rows = {r["policy"]: r for r in _compare(records, "plant", str(path))}
    assert rows["a"] == {
        "policy": "a",
        "records": str(path),
        "episodes": 3,
        "success": 2,
        "admitted": 2,
        "admitted_success": 1,
    }
    assert rows["b"]["episodes"] == 1 and rows["b"]["admitted"] == 0


def test_a_nominal_fixed_plant_executes_as_the_env_without_mismatch():
    spec = {
        "env": "WholeArmGraspDexterousMismatch-v0",
        "task_seed": 4,
        "env_seed": 5000,
        "plant": {},
        "feedback": "closed",
        "kp": 150.0,
        "kd": 3.0,
        "policy": {"kind": "fixed", "params": {"n_segments": 4}},
    }
    fixed = execution_episode(spec)
    (plain,) = evaluate(
        make_policy("fixed", n_segments=4),
        "WholeArmGraspDexterous-v0",
        [4],
        env_kwargs={"feedback": "closed"},
        env_seeds=[5000],
    )
    assert fixed["success"] == plain.success and fixed["cost"] == plain.cost
    assert fixed["switch_times"] == plain.switch_times
    drawn = execution_episode({**spec, "plant": None})  # the episode's own draw differs
    assert drawn["cost"] != plain.cost


def test_failure_kinds_drop_the_numbers():
    assert (
        failure_kind("PyBullet: object drifted from the plan by 10.7 mm / 3.59 deg at t=0.150")
        == "PyBullet: object drifted from the plan"
    )
    assert failure_kind("mode SR-R infeasible at t=0.323: eq. 23: constraint count") == (
        "mode refused: eq. 23: constraint count"
    )
    assert failure_kind("torque 43.7 N m exceeds torque_limit 30.0") == (
        "torque exceeds torque_limit 30.0"
    )


def test_mismatch_limits_quick(tmp_path):
    assert main(["--quick", "--out", str(tmp_path), "--no-progress"]) == 0
    table = (tmp_path / "table.md").read_text()
    for text in (
        "commit",
        "SHA-256",
        "| nominal |",
        "| plant |",
        "wall time",
        "## What breaks the execution",
        "| none | ",
        "| drawn | ",
    ):
        assert text in table
    with (tmp_path / "records.csv").open() as fh:
        (row,) = list(csv.DictReader(fh))
    assert row["task"] == "seed:1" and row["env_seed"] == "2000"
    with (tmp_path / "execution.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [r["plant"] for r in rows] == ["none", "drawn"] and rows[0]["env_seed"] == "2000"
    assert main(["--quick", "--out", str(tmp_path), "--no-progress", "--resume"]) == 0
    assert "3 units resumed" in (tmp_path / "table.md").read_text()


def _execution(plants: str = "{name: a}", execs: str = "{name: e, feedback: open, kp: 1, kd: 0}"):
    return (
        "execution: {policy: {kind: fixed, params: {}}, "
        f"plants: [{plants}], executions: [{execs}]}}\n"
    )


@pytest.mark.parametrize(
    "extra, message",
    [
        ("variants: [{name: x, fields: [radius]}]\n" + _execution(), "fields must be among"),
        (
            "variants: [{name: x, fields: []}]\n" + _execution(plants="{name: a, mass: 2}"),
            "execution.plants: an entry is",
        ),
        (
            "variants: [{name: x, fields: []}]\n"
            + _execution(execs="{name: e, feedback: shut, kp: 1, kd: 0}"),
            "needs feedback open, closed or fallback",
        ),
    ],
)
def test_mismatch_limits_config_errors(tmp_path, capsys, extra, message):
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "env: WholeArmGraspDexterousMismatch-v0\ntask_seeds: [1]\ninclude_default: false\n"
        "env_seeds: [0]\nenv_seed_stride: 1000\ngrid: 0.25\nmax_evaluations: 10\n"
        "null_levels: [0.0]\ncompare: []\n" + extra
    )
    assert main(["--config", str(bad), "--out", str(tmp_path / "o")]) != 0
    assert message in capsys.readouterr().err
