"""The dexterous tier: its file, its tasks and the ``WholeArmGraspDexterous*`` ids."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import wag_gym  # noqa: F401  (registers the ids)
from baselines.policies import FixedPolicy
from wag_gym.envs.task_family import (
    dexterous_split,
    dexterous_task,
    dexterous_tier,
    seeded_wide_task,
)
from wag_gym.envs.whole_arm_grasp import WholeArmGraspEnv
from wag_gym.evaluation.harness import evaluate

TIER = dexterous_tier()
TASKS = TIER["tasks"]
DEXTEROUS = [i for i, e in enumerate(TASKS) if e["kind"] == "dexterous"]


def test_the_tier_has_both_kinds_in_both_splits_and_at_most_a_third_rolling():
    train, held = dexterous_split("train"), dexterous_split("held_out")
    assert set(train).isdisjoint(held) and sorted(train + held) == list(range(len(TASKS)))
    for split in (train, held):
        kinds = [TASKS[i]["kind"] for i in split]
        assert kinds.count("dexterous") >= 1 and kinds.count("rolling") >= 1
    n_rolling = sum(e["kind"] == "rolling" for e in TASKS)
    assert n_rolling <= len(TASKS) / 3
    assert len({e["wide_seed"] for e in TASKS}) == len(TASKS)  # no task twice
    counts = TIER["header"]["counts"]
    assert counts["dexterous"]["held_out"] + counts["rolling"]["held_out"] == len(held)
    with pytest.raises(ValueError, match="split must be 'train' or 'held_out'"):
        dexterous_split("test")


def test_tasks_are_a_pure_function_of_the_index_and_start_from_the_named_grasp():
    for i in (DEXTEROUS[0], DEXTEROUS[-1], dexterous_split("held_out")[0]):
        task, grasp = dexterous_task.__wrapped__(i)
        again, grasp2 = dexterous_task.__wrapped__(i)
        assert task == again == seeded_wide_task(TASKS[i]["wide_seed"]).task
        assert np.array_equal(grasp.theta, grasp2.theta)
        # the stored grasp, to the last bits numba's host-specific compilation may change
        np.testing.assert_allclose(grasp.theta, TASKS[i]["theta"], rtol=1e-12, atol=1e-12)
    for bad in (-1, len(TASKS), 1.5, True):
        with pytest.raises(ValueError, match="dexterous task index"):
            dexterous_task(bad)


@pytest.mark.parametrize("i", DEXTEROUS[:3])
def test_a_dexterous_task_needs_more_than_rolling_and_its_tier_plan_solves_it(i):
    env = WholeArmGraspEnv(physics="model", task_family="dexterous", event_rule="decide",
                           redundancy=True)  # fmt: skip
    rolling = evaluate(FixedPolicy(1), env, task_seeds=[i])[0]
    assert not rolling.success  # all-rolling in one segment from the tier's grasp fails
    env.reset(options={"task_seed": i})
    for index, u, null in TASKS[i]["tier_plan_actions"]:
        _, _, term, _, info = env.step((index, np.array([u, null], np.float32)))
    assert term and info["is_success"]
    assert env.episode_cost == pytest.approx(TASKS[i]["tier_plan_cost"], rel=1e-12)
    assert any(c in " ".join(TASKS[i]["tier_plan"]) for c in "S")  # it uses a sliding mode


def test_the_dexterous_ids_draw_only_training_tasks():
    env = gym.make("WholeArmGraspDexterous-v0", physics="model")
    train = {TASKS[i]["wide_seed"] for i in dexterous_split("train")}
    held = {TASKS[i]["wide_seed"] for i in dexterous_split("held_out")}
    seen = set()
    for seed in range(6):
        env.reset(seed=seed)
        # the tier task by its stored initial grasp (cheap), then the task itself (cached: the
        # env's draw built it), instead of building every wide draw again
        theta = env.unwrapped.grasp.theta
        match = [i for i, e in enumerate(TASKS) if np.allclose(e["theta"], theta, 0, 1e-12)]
        assert len(match) == 1 and env.unwrapped.task == dexterous_task(match[0])[0]
        wide_seed = TASKS[match[0]]["wide_seed"]
        assert wide_seed in train and wide_seed not in held
        seen.add(wide_seed)
    assert len(seen) >= 2
    env.reset(options={"task_seed": dexterous_split("held_out")[0]})  # selectable by index
    assert env.unwrapped.task == dexterous_task(dexterous_split("held_out")[0])[0]
    env.close()


def test_the_builder_checks_candidates_and_resumes(tmp_path, monkeypatch):
    """``experiments.dexterous_tier --quick`` on the committed study's records: the first
    candidates are checked (rolling from one more grasp, the tier's env), written, and a rerun
    checks nothing again."""
    from experiments import dexterous_tier

    records = Path(__file__).resolve().parents[1] / "results/reachable_set/records.jsonl"
    argv = ["--quick", "--records", str(records), "--out", str(tmp_path / "tier.json"),
            "--checks", str(tmp_path / "checks.jsonl")]  # fmt: skip
    assert dexterous_tier.main(argv) == 0
    doc = json.loads((tmp_path / "tier.json").read_text())
    checks = (tmp_path / "checks.jsonl").read_text().splitlines()
    assert doc["header"]["n_candidates"] == len(checks) == 2
    kept = [e for e in doc["tasks"] if e["kind"] == "dexterous"]
    assert len(kept) + len(doc["header"]["rejected"]) == 2
    for e in kept:  # the committed tier names the same plan for the same draw
        same = [t for t in TASKS if t["wide_seed"] == e["wide_seed"]]
        assert not same or np.allclose(same[0]["theta"], e["theta"], rtol=1e-12, atol=1e-12)

    def no_check(*args):
        raise AssertionError("a resumed build checked a candidate again")

    monkeypatch.setattr(dexterous_tier, "_check_candidate", no_check)
    assert dexterous_tier.main(argv) == 0  # resumed from the checks file
    assert (tmp_path / "checks.jsonl").read_text().splitlines() == checks
    assert json.loads((tmp_path / "tier.json").read_text())["tasks"] == doc["tasks"]
    missing = ["--quick", "--records", str(tmp_path / "none.jsonl"), "--out", str(tmp_path / "x")]
    assert dexterous_tier.main(missing) == 2  # one line on stderr, no traceback
