"""Dataset aggregation for the tier's clones (experiments.dagger)."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import wag_gym  # noqa: F401  (registers the ids)
from experiments import dagger
from experiments.clone_agent import _clone, demonstration_unit, save_clone, task_options
from wag_gym.envs.task_family import dexterous_split
from wag_gym.evaluation.sb3 import load_agent

ENV_ID = "WholeArmGraspDexterousDiscrete-v0"
CLONE = {"env_id": ENV_ID, "net_arch": [64, 64], "bc_learning_rate": 1e-3}


@pytest.fixture(scope="module")
def taught(tmp_path_factory):
    """A tier train task's bound plan (budget 60) and a clone fitted to it, saved as a run."""
    task = {"source": "tier", "seed": dexterous_split("train")[0]}
    row = demonstration_unit({"env_id": ENV_ID, "max_evaluations": 60, **task})
    assert row["found"] and len(row["demos"]) >= 2
    model, _ = _clone(CLONE, [row], seed=0, epochs=300)
    run = tmp_path_factory.mktemp("dagger") / "run"
    save_clone(run, model, CLONE, 0, {"test": True})
    return task, row, run


def _spec(task, run, teacher, labelled=()):
    return {
        "env_id": ENV_ID,
        "max_evaluations": 60,
        "task": task,
        "agents": [str(run)],
        "agents_sha256": ["test"],
        "teacher": list(teacher),
        "labelled": list(labelled),
    }


def test_reproduces_compares_the_agents_choice_at_every_demonstrated_state(taught):
    """The fitted clone takes the bound's action at each of its states; a plan with one action
    changed is not reproduced."""
    _, row, run = taught
    agent = load_agent(run)
    assert dagger.reproduces(agent, row["demos"])
    changed = [dict(d) for d in row["demos"]]
    allowed = [k for k, c in enumerate(changed[-1]["mask"]) if c == "1"]
    changed[-1]["action"] = next(k for k in allowed if k != changed[-1]["action"])
    assert not dagger.reproduces(agent, changed)


def test_rollout_labels_exactly_the_states_off_the_teachers_path(taught):
    """On its own path the learner is given no label. Against a teacher that differs at the
    first decision, every later state the learner reaches is searched, each label is the
    expert's plan from that very state (its first observation is the state's; it replays to
    the goal), a state labelled before is not searched again, and a known dead end stops the
    rollout."""
    task, row, run = taught
    teacher = [d["action"] for d in row["demos"]]
    same = dagger.rollout_unit(_spec(task, run, teacher))
    assert same == {"steps": len(teacher), "success": True, "end": "episode", "labels": []}

    forged = [teacher[0] + 1, *teacher[1:]]
    res = dagger.rollout_unit(_spec(task, run, forged))
    assert res["success"] and res["steps"] == len(teacher)
    assert [lab["prefix"] for lab in res["labels"]] == [teacher[:k] for k in range(1, len(teacher))]
    env = gym.make(ENV_ID, physics="model")
    for lab in res["labels"]:
        assert lab["found"] and lab["n_evaluations"] >= len(lab["demos"])
        obs, _ = env.reset(options=task_options(task))
        for a in lab["prefix"]:
            obs, *_ = env.step(a)
        info = {}
        for d in lab["demos"]:
            assert np.array_equal(np.float32(d["obs"]), obs)
            masks = env.get_wrapper_attr("action_masks")()
            assert d["mask"] == "".join("1" if b else "0" for b in masks)
            obs, _, _, _, info = env.step(d["action"])
        assert info["is_success"]
    env.close()

    known = [[lab["prefix"], lab["found"]] for lab in res["labels"]]
    assert dagger.rollout_unit(_spec(task, run, forged, known))["labels"] == []
    dead = dagger.rollout_unit(_spec(task, run, forged, [[teacher[:1], False]]))
    assert dead == {"steps": 1, "success": False, "end": "no plan", "labels": []}


def test_quick_study_runs_resumes_bit_for_bit_and_refuses_bad_rounds(tmp_path, capsys):
    """The quick study writes a round per refit; a --resume run recomputes nothing but the
    fits and gives the same rounds; a bad ``rounds`` is refused by value."""
    out, runs = tmp_path / "out", tmp_path / "runs"
    args = ["--quick", "--out", str(out), "--runs", str(runs), "--no-progress"]
    assert dagger.main(args) == 0
    first = json.loads((out / "summary.json").read_text())
    assert [e["round"] for e in first["rounds"]] == [0, 1]
    assert (runs / "round_1" / "seed_0" / "model.zip").is_file()
    assert "| round | states labelled" in (out / "table.md").read_text()
    assert dagger.main([*args, "--resume"]) == 0
    again = json.loads((out / "summary.json").read_text())

    def rounds(s):  # what the seeds fix (not the wall times)
        return [(e["losses"], e["reproduced"], e["labelled_decisions"],
                 {k: {split: r["outcomes"] for split, r in row.items()}
                  for k, row in e["rows"].items()}) for e in s["rounds"]]  # fmt: skip

    assert rounds(again) == rounds(first)
    bad = tmp_path / "bad.yaml"
    bad.write_text((dagger.DEFAULT_CONFIG.read_text()).replace("rounds: 2", "rounds: -1"))
    capsys.readouterr()
    assert dagger.main(["--config", str(bad), "--out", str(out), "--runs", str(runs)]) == 2
    assert "rounds must be an integer >= 0, got -1" in capsys.readouterr().err
