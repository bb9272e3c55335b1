"""The study of clones that also observe the task's parameters (experiments.task_features)."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import torch as th

import wag_gym  # noqa: F401  (registers the ids)
from experiments import task_features as tf
from wag_gym.task import DEFAULT_TASK

ALL = list(tf.TASK_FEATURES)


def test_task_features_scale_each_parameter_over_the_wide_family():
    """The paper's task sits where its values lie in each range; a parameter at a range's end
    maps to 0 or 1; an unknown name is refused by name."""
    f = tf.task_features(tf.task_parameters(DEFAULT_TASK), ALL)
    expected = [(0.2 - 0.1) / 0.3, (0.185 - 0.17) / 0.03, (0.15 - 0.13) / 0.03, 0.5,
                (0.010 - 0.005) / 0.007]  # fmt: skip
    assert f.dtype == np.float32 and np.allclose(f, expected, atol=1e-6)
    at_end = tf.task_parameters(DEFAULT_TASK.replace(mu=0.4))
    assert tf.task_features(at_end, ["mu"])[0] == pytest.approx(1.0)
    assert tf.task_features(at_end, []).shape == (0,)
    with pytest.raises(ValueError, match="'friction'"):
        tf.task_features(at_end, ["friction"])


class _Recorder:
    """A stand-in agent that records the observation it was given."""

    name = "recorder"

    def reset(self, env):
        pass

    def action_ranking(self, obs, env):
        self.seen = obs
        return ["a"]

    def act(self, obs, env):
        self.seen = obs
        return "a"


def test_task_aware_appends_the_env_tasks_parameters_as_the_wrapper_does():
    """What TaskAware shows the agent in any env equals TaskFeatures' observation of that env,
    and it follows the env's task (two frictions, two observations)."""
    env = gym.make("WholeArmGraspDexterous-v0", physics="model")
    wrapped = tf.TaskFeatures(env, ["mu", "object_mass"])
    agent = _Recorder()
    aware = tf.TaskAware(agent, ["mu", "object_mass"])
    seen = []
    for mu in (0.15, 0.35):
        obs, _ = wrapped.reset(options={"task": DEFAULT_TASK.replace(mu=mu)})
        base = env.unwrapped._observation()
        aware.act(base, env.unwrapped)
        assert np.array_equal(agent.seen, obs) and obs.shape == (base.shape[0] + 2,)
        assert wrapped.observation_space.contains(obs)
        aware.action_ranking(base, env.unwrapped)
        seen.append(agent.seen[-2])
    assert seen == pytest.approx([(0.15 - 0.1) / 0.3, (0.35 - 0.1) / 0.3])
    env.close()


def test_quick_run_and_the_plain_variant_is_the_clone_studys_fit(tmp_path):
    """The quick study runs end to end; with no parameters observed the clone is bit for bit
    the clone study's own fit of the same demonstrations; a bad variant is refused."""
    from experiments import clone_agent

    out = tmp_path / "out"
    assert tf.main(["--quick", "--out", str(out), "--no-progress"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert set(s["variants"]) == {"none", "friction", "all"}
    for res in s["variants"].values():
        assert {"clone seed 0", "clone seed 0 + lookahead 3 top 2"} <= set(res["rows"])
    table = (out / "table.md").read_text()
    assert "[all: mu, semi_axis_a, semi_axis_b, object_mass, link_radius]" in table
    # the plain variant's model is clone_agent._clone's on the same rows
    rows = [json.loads(line)["result"] for line in (out / "demonstrations.jsonl").open()]
    rows = [r for r in rows if r["demos"]]
    cfg = {"env_id": "WholeArmGraspDexterousDiscrete-v0", "net_arch": [8], "bc_learning_rate": 1e-3}
    env = tf.TaskFeatures(clone_agent.model_env(cfg["env_id"]), [])
    plain = clone_agent._clone(cfg, rows, 0, 5)[0].policy.state_dict()
    wrapped = clone_agent._clone(cfg, rows, 0, 5, env, [np.zeros(0)] * len(rows))[0]
    wrapped = wrapped.policy.state_dict()
    assert all(th.equal(plain[k], wrapped[k]) for k in plain)
    bad = tmp_path / "bad.yaml"
    text = tf.DEFAULT_CONFIG.read_text().replace("friction: [mu]", "friction: [friction]")
    bad.write_text(text)
    assert tf.main(["--config", str(bad), "--out", str(out)]) == 2
