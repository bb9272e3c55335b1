"""Behaviour cloning (agents.imitation) and the agent-limits study (experiments.agent_limits)."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from sb3_contrib import MaskablePPO

import wag_gym  # noqa: F401 (registers the ids)
from agents.imitation import behaviour_clone


@pytest.fixture(scope="module")
def demos():
    """Random observations of the Discrete id, random masks, a demonstrated allowed action each."""
    env = gym.make("WholeArmGraspDiscrete-v0", physics="model")
    rng = np.random.default_rng(0)
    n, k = 24, env.action_space.n
    obs = np.array([env.observation_space.sample() for _ in range(n)])
    masks = rng.random((n, k)) < 0.3
    masks[np.arange(n), rng.integers(k, size=n)] = True
    act = np.array([rng.choice(np.flatnonzero(m)) for m in masks])
    return env, obs, act, masks


def test_cloning_reproduces_the_demonstrations_under_their_masks(demos):
    env, obs, act, masks = demos
    model = MaskablePPO("MlpPolicy", env, seed=0, device="cpu")
    before, _ = model.predict(obs, deterministic=True, action_masks=masks)
    losses = behaviour_clone(model, obs, act, masks, epochs=300, learning_rate=3e-3)
    after, _ = model.predict(obs, deterministic=True, action_masks=masks)
    assert losses[-1] < 0.1 * losses[0]
    assert np.array_equal(after, act) and not np.array_equal(before, act)
    # the masks enter the likelihood: the same fit without them is a different (harder) problem
    other = MaskablePPO("MlpPolicy", env, seed=0, device="cpu")
    unmasked = behaviour_clone(other, obs, act, np.ones_like(masks), epochs=1)
    assert unmasked[0] > losses[0]


def test_cloning_refuses_bad_demonstrations(demos):
    env, obs, act, masks = demos
    model = MaskablePPO("MlpPolicy", env, seed=0, device="cpu")
    forbidden = masks.copy()
    forbidden[3, act[3]] = False
    with pytest.raises(ValueError, match="demonstration 3 takes action"):
        behaviour_clone(model, obs, act, forbidden)
    with pytest.raises(ValueError, match="aligned"):
        behaviour_clone(model, obs[:-1], act, masks)
    with pytest.raises(ValueError, match="epochs"):
        behaviour_clone(model, obs, act, masks, epochs=0)


def test_agent_limits_quick_run(tmp_path):
    from experiments import agent_limits

    assert agent_limits.main(["--quick", "--out", str(tmp_path)]) == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    rows = s["rows"]
    assert set(rows) == {"bound", "rehearsed bound", "fixed-4", "shipped agent", "BC seed 0",
                         "BC seed 0, 1 train tasks"}  # fmt: skip
    for name, r in rows.items():
        assert r.get("train", {"n": 2})["n"] == r["held_out"]["n"] == 2, name
    # a plan PyBullet executes is a plan the model found: the rehearsed bound is at most the bound
    rehearsed = s["rehearsed_bound_per_task"]
    assert "train" not in rows["rehearsed bound"] and len(rehearsed) == 2
    assert rows["rehearsed bound"]["held_out"]["success"] <= rows["bound"]["held_out"]["success"]
    for seed, r in rehearsed.items():
        assert r["n_rehearsals"] >= r["found"], seed  # a found plan was rehearsed
        assert r["found"] <= s["bound_per_task"]["held_out"][seed]["found"], seed
    # the bound's plans replay through the encoding and teach the clones
    assert rows["bound"]["train"]["success"] == 2 and s["n_demonstrations"] >= 2
    taught = rows["BC seed 0, 1 train tasks"]["taught"]
    assert taught["tasks"] == 1 and 1 <= taught["decisions"] < s["n_demonstrations"]
    table = (tmp_path / "table.md").read_text()
    assert "bound: exhaustive over the encoding's actions" in table
    assert "against the number of train tasks they were taught" in table


def test_clone_agent_quick_run(tmp_path):
    """The demonstrations replay through the encoding, the clones are loadable runs, and the
    taught draws stay outside the held-out tier's pool."""
    from experiments import clone_agent
    from wag_gym.envs.task_family import seeded_wide_task
    from wag_gym.evaluation.sb3 import load_agent

    out, runs = tmp_path / "out", tmp_path / "runs"
    assert clone_agent.main(["--quick", "--out", str(out), "--runs", str(runs),
                             "--no-progress"]) == 0  # fmt: skip
    s = json.loads((out / "summary.json").read_text())
    assert s["tasks"] == {"tier_train": 1, "tier_train_solved": 1, "wide": 2, "wide_solved": 1}
    agents = {"shipped agent", "clone seed 0"}
    assert set(s["rows"]) == {"fixed-4", *agents, *(f"{a} + lookahead 3" for a in agents)}
    assert set(s["pybullet_rows"]) == set(s["rows"])
    assert all(r["n"] == 1 and 0 <= r["success"] <= 1 for r in s["pybullet_rows"].values())
    for agent in agents:  # the lookahead never solves fewer model tasks than the agent alone
        for split, row in s["rows"][agent].items():
            assert s["rows"][f"{agent} + lookahead 3"][split]["success"] >= row["success"]
    assert [c["wide_draws"] for c in s["scaling"]] == [0, 1, 2] and (out / "scaling.png").is_file()
    # a wide draw's demonstrations are what the env shows along the plan, under its masks
    unit = clone_agent.demonstration_unit(
        {"env_id": "WholeArmGraspDexterousDiscrete-v0", "max_evaluations": 60, "source": "wide",
         "seed": 1000}
    )  # fmt: skip
    assert unit["found"] and unit["demos"]
    env = gym.make("WholeArmGraspDexterousDiscrete-v0", physics="model")
    draw = seeded_wide_task(1000)
    obs, _ = env.reset(options={"task": draw.task, "grasp": draw.grasp})
    for d in unit["demos"]:
        assert np.array_equal(np.float32(d["obs"]), obs)
        assert d["mask"][d["action"]] == "1"
        assert np.array_equal(np.array([c == "1" for c in d["mask"]]),
                              env.get_wrapper_attr("action_masks")())  # fmt: skip
        obs, _, _, _, info = env.step(d["action"])
    assert info["is_success"]
    # a rehearsed unit demonstrates a plan that PyBullet executes to the goal
    spec = {"env_id": "WholeArmGraspDexterousDiscrete-v0", "max_evaluations": 60,
            "source": "wide", "seed": 1000, "rehearse": True}  # fmt: skip
    rehearsed = clone_agent.demonstration_unit(spec)
    assert rehearsed["found"] and rehearsed["n_rehearsals"] >= 1 and rehearsed["demos"]
    world = gym.make("WholeArmGraspDexterousDiscrete-v0", physics="pybullet")
    world.reset(options={"task": draw.task, "grasp": draw.grasp})
    for d in rehearsed["demos"]:
        _, _, terminated, _, info = world.step(d["action"])
    assert terminated and info["is_success"]
    world.close()
    # the clone is a run directory the harness loads, and a function of its seed and data
    policy = load_agent(runs / "seed_0")
    assert policy.bins == 5 and policy.null_levels == (-1.0, 0.0, 1.0)
    cfg = {"env_id": "WholeArmGraspDexterousDiscrete-v0", "net_arch": [8], "bc_learning_rate": 1e-3}
    again = [clone_agent._clone(cfg, [unit], 0, 5)[0].policy.state_dict() for _ in range(2)]
    assert all(th.equal(again[0][k], again[1][k]) for k in again[0])
    # a taught draw inside the study's seeds (where the held-out tier comes from) is refused
    bad = tmp_path / "bad.yaml"
    text = (clone_agent.DEFAULT_CONFIG).read_text().replace("wide_seeds: [1000, 1800]",
                                                            "wide_seeds: [150, 300]")  # fmt: skip
    bad.write_text(text)
    assert clone_agent.main(["--config", str(bad), "--out", str(out)]) == 2


def test_versus_planner_pairs_the_tasks_both_solve():
    """The cost comparison uses only (task, planner seed) pairs both solve, and the time ratio
    is the planner seeds' mean decision time over the policy's."""
    from experiments.clone_agent import versus_planner

    rows = {
        "planner-10 seed 0": {"decision_time": 4.0, "outcomes": {"1": [True, 10.0],
                                                                  "2": [True, 20.0],
                                                                  "3": [False, 0.0]}},
        "planner-10 seed 1": {"decision_time": 2.0, "outcomes": {"1": [False, 0.0],
                                                                  "2": [True, 30.0],
                                                                  "3": [True, 40.0]}},
        "agent": {"decision_time": 0.03, "outcomes": {"1": [True, 12.0], "2": [True, 24.0],
                                                      "3": [False, 1.0]}},
        "none": {"decision_time": 1.5, "outcomes": {"1": [False, 0.0], "2": [False, 0.0],
                                                    "3": [False, 0.0]}},
    }  # fmt: skip
    v = versus_planner(rows)
    assert set(v) == {"agent", "none"}
    assert v["agent"]["pairs"] == 3  # task 1 with seed 0, task 2 with both seeds
    assert v["agent"]["cost"] == pytest.approx((12 + 24 + 24) / 3)
    assert v["agent"]["planner_cost"] == pytest.approx((10 + 20 + 30) / 3)
    assert v["agent"]["time_ratio"] == pytest.approx(3.0 / 0.03)
    assert v["none"] == {"pairs": 0, "cost": None, "planner_cost": None, "time_ratio": 2.0}
    assert versus_planner({"agent": rows["agent"]}) == {}


def test_clone_agent_rehearsed_quick_run(tmp_path):
    """The rehearsed config's rows: the rehearsed lookahead and the planner in PyBullet only,
    each non-planner row compared with the planner; planner rows need PyBullet."""
    from experiments import CONFIG_DIR, clone_agent

    out, runs = tmp_path / "out", tmp_path / "runs"
    config = CONFIG_DIR / "clone_agent_rehearsed.yaml"
    assert clone_agent.main(["--config", str(config), "--quick", "--out", str(out), "--runs",
                             str(runs), "--no-progress"]) == 0  # fmt: skip
    s = json.loads((out / "summary.json").read_text())
    agents = {"shipped agent", "clone seed 0"}
    rehearsed = {f"{a} + rehearsed lookahead 3" for a in agents}
    assert not rehearsed & set(s["rows"])
    assert set(s["pybullet_rows"]) == {*s["rows"], *rehearsed, "planner-1 seed 0"}
    assert set(s["versus_planner"]) == set(s["pybullet_rows"]) - {"planner-1 seed 0"}
    assert all(set(r["outcomes"]) == {"1"} for r in s["pybullet_rows"].values())
    table = (out / "table.md").read_text()
    assert "| clone seed 0 + rehearsed lookahead 3 | " in table
    assert "cost vs the planner on the pairs both solve" in table
    bad = tmp_path / "bad.yaml"
    bad.write_text(config.read_text().replace("pybullet: true", "pybullet: false"))
    assert clone_agent.main(["--config", str(bad), "--out", str(out)]) == 2
    bad.write_text(config.read_text().replace("seeds: [0, 1, 2]}", "seeds: []}"))
    assert clone_agent.main(["--config", str(bad), "--out", str(out)]) == 2


def test_clone_agent_teaches_a_draw_from_its_admissible_grasps(tmp_path):
    """wide_grasps: a draw's k-th admissible grasp is the start its demonstrations record, a
    missing grasp gives a row without a plan, and bad lists are refused."""
    from experiments import CONFIG_DIR, clone_agent
    from wag_gym.envs.task_family import seeded_wide_task
    from wag_gym.grasp import admissible_grasps

    spec = {"env_id": "WholeArmGraspDexterousDiscrete-v0", "max_evaluations": 60,
            "source": "wide", "seed": 1000}  # fmt: skip
    draw = seeded_wide_task(1000)
    grasps = admissible_grasps(draw.task)
    env = gym.make("WholeArmGraspDexterousDiscrete-v0", physics="model")
    starts = {}
    for k in (0, 1):
        unit = clone_agent.demonstration_unit({**spec, "grasp": k})
        obs, _ = env.reset(options={"task": draw.task, "grasp": grasps[k]})
        if unit["found"]:
            assert np.array_equal(np.float32(unit["demos"][0]["obs"]), obs)
        starts[k] = obs
    assert not np.array_equal(starts[0], starts[1])  # two grasps, two starts
    missing = clone_agent.demonstration_unit({**spec, "grasp": len(grasps)})
    assert not missing["found"] and missing["demos"] == [] and missing["n_evaluations"] == 0
    out, runs = tmp_path / "out", tmp_path / "runs"
    config = CONFIG_DIR / "clone_agent_grasps.yaml"
    assert clone_agent.main(["--config", str(config), "--quick", "--out", str(out), "--runs",
                             str(runs), "--no-progress"]) == 0  # fmt: skip
    s = json.loads((out / "summary.json").read_text())
    assert s["tasks"]["wide"] == 8  # two draws x four starts
    units = [json.loads(line)["key"] for line in (out / "units.jsonl").read_text().splitlines()]
    assert units[1:] == [f"wide|{s}" + g for s in (1000, 1001)
                         for g in ("", "|grasp=0", "|grasp=1", "|grasp=2")]  # fmt: skip
    bad = tmp_path / "bad.yaml"
    for grasps_text in ("[]", "[-2]", "[0, 0]", "[true]"):
        bad.write_text(config.read_text().replace("wide_grasps: [-1, 0, 1, 2]",
                                                  f"wide_grasps: {grasps_text}"))  # fmt: skip
        assert clone_agent.main(["--config", str(bad), "--out", str(out)]) == 2
