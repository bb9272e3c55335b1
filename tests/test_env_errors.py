"""The environment's clear errors: bad arguments, misuse of the API, no state corrupted."""

from __future__ import annotations

import math
import pickle

import gymnasium as gym
import numpy as np
import pytest

import wag_gym  # noqa: F401  (registers the ids)
from wag_gym.modes import mode_index
from wag_gym.task import DEFAULT_TASK

ROLL = (mode_index("-R-R"), np.array([1.0], dtype=np.float32))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"render_size": (-5, 5)}, "render_size"),
        ({"render_size": (0, 0)}, "render_size"),
        ({"render_size": (640.0, 480)}, "render_size"),
        ({"render_size": 5}, "render_size"),
        ({"reward_scale": math.nan}, "reward_scale"),
        ({"reward_scale": -1.0}, "reward_scale"),
        ({"failure_penalty": math.nan}, "failure_penalty"),
        ({"failure_penalty": math.inf}, "failure_penalty"),
        ({"goal_tolerance": (1,)}, "goal_tolerance"),
        ({"goal_tolerance": (0.005, -1.0)}, "goal_tolerance"),
        ({"min_segment": math.nan}, "min_segment"),
        ({"torque_limit": "big"}, "torque_limit"),
        ({"max_decisions": True}, "max_decisions"),
        ({"physics": "mujoco"}, "physics"),
    ],
)
def test_bad_arguments_name_the_value(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("WholeArmGrasp-v0", **{"physics": "model", **kwargs})


@pytest.mark.parametrize("physics", ["model", "pybullet"])
def test_step_before_reset_and_after_close_raise_clear_errors(physics):
    env = gym.make("WholeArmGrasp-v0", physics=physics).unwrapped
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(ROLL)
    env.reset(seed=0)
    env.close()
    with pytest.raises(RuntimeError, match="after close"):
        env.step(ROLL)
    env.reset(seed=0)  # a closed env may be reset again
    _, _, terminated, _, info = env.step(ROLL)
    assert terminated and info["is_success"]
    with pytest.raises(RuntimeError, match="after the episode terminated"):
        env.step(ROLL)
    env.close()


def test_render_before_reset_is_a_clear_error():
    env = gym.make("WholeArmGrasp-v0", physics="model", render_mode="rgb_array").unwrapped
    with pytest.raises(RuntimeError, match="reset"):
        env.render()
    env.reset(seed=0)
    assert env.render().shape == (360, 480, 3)
    env.close()


def test_an_unpickled_pybullet_env_says_why_it_cannot_step():
    env = gym.make("WholeArmGrasp-v0").unwrapped
    env.reset(seed=0)
    copy = pickle.loads(pickle.dumps(env))
    with pytest.raises(RuntimeError, match="unpickled"):
        copy.step(ROLL)
    copy.reset(seed=0)
    assert copy.step(ROLL)[4]["is_success"]
    copy.close()
    env.close()


def test_a_failed_reset_keeps_the_episode_in_progress():
    env = gym.make("WholeArmGrasp-v0", physics="model").unwrapped
    env.reset(seed=0)
    env.step((mode_index("-R-R"), np.array([0.3], dtype=np.float32)))
    before = (env.t, env.task, env.theta.copy(), env.decisions, len(env.segments))
    bad = DEFAULT_TASK.replace(q_start=(0.0, 0.8, 0.0))  # no initial grasp reaches it
    for options in ({"task": bad}, {"task": "paper"}, {"task_seed": -1}, {"colour": 1}):
        with pytest.raises(ValueError):
            env.reset(options=options)
        after = (env.t, env.task, env.theta, env.decisions, len(env.segments))
        assert after[:2] == before[:2] and after[3:] == before[3:]
        np.testing.assert_array_equal(after[2], before[2])
    _, _, terminated, _, info = env.step((mode_index("-R-R"), np.array([1.0], np.float32)))
    assert terminated and info["is_success"]  # the episode goes on to the goal


def test_the_native_id_takes_the_fraction_at_any_float_precision():
    """The same plan as float32, float64 or a plain number: the fraction is used as given."""
    costs = []
    for frac in (np.array([0.5], np.float32), np.array([0.5]), 0.5, [0.5]):
        env = gym.make("WholeArmGrasp-v0", physics="model")
        env.reset(seed=0)
        costs.append(env.step((mode_index("-R-R"), frac))[4]["cost"])
        env.close()
    assert len(set(costs)) == 1
    env = gym.make("WholeArmGrasp-v0", physics="model")
    env.reset(seed=0)
    for bad in ((True, 0.5), (0, 1.5), (0, np.array([0.5, 0.5])), (2.0, 0.5), ("R", 0.5)):
        with pytest.raises(ValueError, match="invalid action"):
            env.step(bad)
    env.close()


def test_a_segment_longer_than_any_task_is_refused_before_it_allocates():
    from wag_gym.mechanics.inverse import solve_segment
    from wag_gym.task import MAX_STEPS

    theta = wag_gym.initial_grasp(DEFAULT_TASK).theta
    with pytest.raises(ValueError, match=f"at most {MAX_STEPS}"):
        solve_segment(DEFAULT_TASK, "-R-R", 0.0, 1e6, theta)
