"""WholeArmGrasp-v0: API conventions, robustness, reproducibility, model-vs-PyBullet agreement."""

from __future__ import annotations

import hashlib
import json
import math
import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pybullet
import pytest
from gymnasium.utils.env_checker import check_env

import wag_gym
from wag_gym.envs import ENV_IDS
from wag_gym.export import trajectory_columns, write_episode_csv
from wag_gym.modes import mode_index

ROLL = (mode_index("-R-R"), np.array([1.0], dtype=np.float32))  # one all-rolling segment


def _act(mode: str, u: float):
    return mode_index(mode), np.array([u], dtype=np.float32)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_checker_passes_with_warnings_as_errors(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id, physics="model")
        check_env(env.unwrapped, skip_render_check=True)
        env.close()


def test_gymnasium_checker_pybullet_and_render():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make("WholeArmGrasp-v0", render_mode="rgb_array")
        check_env(env.unwrapped)
        env.close()


@pytest.mark.parametrize("env_id", [i for i in ENV_IDS if "Box" in i or "Discrete" in i])
def test_sb3_checker_passes(env_id):
    from stable_baselines3.common.env_checker import check_env as sb3_check

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id, physics="model")
        sb3_check(env, warn=True)
        env.close()


def test_make_without_import():
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            "import gymnasium as gym; e = gym.make('wag_gym:WholeArmGrasp-v0',"
            " physics='model'); print(e.reset(seed=0)[0].shape)",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "(37,)"


def _rollout(env, actions, seed=0):
    obs, info = env.reset(seed=seed)
    trace = [(obs.tobytes(), json.dumps(info, sort_keys=True, default=str))]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        trace.append((obs.tobytes(), r, term, trunc, json.dumps(info, sort_keys=True, default=str)))
        if term or trunc:
            break
    return trace


PLAN = [_act("-R-R", 0.4), _act("-R-R", 0.2), _act("-R-S", 1.0)]


def test_same_seed_and_actions_are_bit_identical_and_envs_independent():
    a = gym.make("WholeArmGrasp-v0")
    b = gym.make("WholeArmGrasp-v0")
    first = _rollout(a, PLAN)
    # interleave b with a second run of a: neither disturbs the other
    a.reset(seed=0)
    b.reset(seed=0)
    ta, tb = [], []
    for act in PLAN:
        ta.append(a.step(act)[:3])
        tb.append(b.step(act)[:3])
    again = _rollout(a, PLAN)
    assert first == again
    assert [(o.tobytes(), r, t) for o, r, t in ta] == [(o.tobytes(), r, t) for o, r, t in tb]
    assert [x[0] for x in first[1:]] == [o.tobytes() for o, _, _ in ta]
    a.close()
    b.close()


_DIGEST = """
import hashlib, json, numpy as np, gymnasium as gym, wag_gym
from wag_gym.modes import mode_index
env = gym.make("WholeArmGrasp-v0")
h = hashlib.sha256()
obs, info = env.reset(seed=0)
h.update(obs.tobytes())
for m, u in [("-R-R", 0.4), ("-R-R", 0.2), ("-R-S", 1.0)]:
    obs, r, term, trunc, info = env.step((mode_index(m), np.array([u], dtype=np.float32)))
    h.update(obs.tobytes()); h.update(np.float64(r).tobytes())
    h.update(json.dumps(info, sort_keys=True, default=str).encode())
    if term: break
print(h.hexdigest())
"""


def test_bit_identical_across_processes():
    digests = {
        subprocess.run(
            [sys.executable, "-c", _DIGEST], capture_output=True, text=True, check=True
        ).stdout.strip()
        for _ in range(2)
    }
    assert len(digests) == 1
    h = hashlib.sha256()
    env = gym.make("WholeArmGrasp-v0")
    obs, _ = env.reset(seed=0)
    h.update(obs.tobytes())
    for a in PLAN:
        obs, r, term, _, info = env.step(a)
        h.update(obs.tobytes())
        h.update(np.float64(r).tobytes())
        h.update(json.dumps(info, sort_keys=True, default=str).encode())
        if term:
            break
    assert digests == {h.hexdigest()}


def test_pickle_and_subproc_vec_env_spawn():
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    env = gym.make("WholeArmGraspDiscrete-v0", physics="model")
    env.reset(seed=0)
    clone = pickle.loads(pickle.dumps(env.unwrapped))
    assert np.array_equal(clone.reset(seed=0)[0], env.reset(seed=0)[0])
    pb = gym.make("WholeArmGrasp-v0")
    pb.reset(seed=0)
    restored = pickle.loads(pickle.dumps(pb.unwrapped))
    with pytest.raises(RuntimeError, match="reset"):
        restored.step(ROLL)
    assert restored.reset(seed=0)[0].shape == (37,)
    restored.close()
    pb.close()
    # spawned workers import nothing: the "module:id" form imports wag_gym there
    vec = make_vec_env(
        "wag_gym:WholeArmGraspDiscrete-v0",
        n_envs=2,
        vec_env_cls=SubprocVecEnv,
        vec_env_kwargs={"start_method": "spawn"},
        env_kwargs={"physics": "model"},
    )
    obs = vec.reset()
    masks = np.array(vec.env_method("action_masks"))
    assert obs.shape == (2, 37) and masks.shape == (2, 80) and masks.any(axis=1).all()
    obs, rew, done, infos = vec.step(np.array([np.flatnonzero(m)[0] for m in masks]))
    assert np.all(np.isfinite(rew)) and "is_success" in infos[0]
    vec.close()


def test_close_twice_and_no_leaked_clients():
    before = {i for i in range(2000) if pybullet.getConnectionInfo(i)["isConnected"]}
    for _ in range(1000):
        env = gym.make("WholeArmGrasp-v0")
        env.reset(seed=0)
        env.close()
        env.close()
    after = {i for i in range(2000) if pybullet.getConnectionInfo(i)["isConnected"]}
    assert after == before


@pytest.mark.parametrize(
    "action",
    [
        (16, np.array([0.5], dtype=np.float32)),
        (0, np.array([1.5], dtype=np.float32)),
        (0, np.array([np.nan], dtype=np.float32)),
        (0, np.array([0.5, 0.5], dtype=np.float32)),
        "roll",
        3,
        None,
    ],
)
def test_invalid_actions_raise_clear_errors(action):
    env = gym.make("WholeArmGrasp-v0", physics="model")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"invalid action .* expected an element of Tuple"):
        env.unwrapped.step(action)
    # the state is untouched: a valid action still works and gives the usual result
    obs, r, term, _, info = env.unwrapped.step(ROLL)
    assert term and info["is_success"]


def test_invalid_encoded_actions():
    box = gym.make("WholeArmGraspBox-v0", physics="model").unwrapped
    box.reset(seed=0)
    with pytest.raises(ValueError, match="Box"):
        box.step(np.full(17, np.nan, dtype=np.float32))
    disc = gym.make("WholeArmGraspDiscrete-v0", physics="model").unwrapped
    disc.reset(seed=0)
    with pytest.raises(ValueError, match="Discrete"):
        disc.step(80)


def test_step_after_termination_raises():
    env = gym.make("WholeArmGrasp-v0", physics="model").unwrapped
    env.reset(seed=0)
    env.step(ROLL)
    with pytest.raises(RuntimeError, match="after the episode terminated"):
        env.step(ROLL)


def test_random_actions_never_produce_nan_or_exceptions():
    env = gym.make("WholeArmGrasp-v0", physics="model").unwrapped
    env.action_space.seed(0)
    env.reset(seed=0)
    steps = 0
    while steps < 3000:
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        steps += 1
        assert np.all(np.isfinite(obs)) and math.isfinite(r)
        assert env.observation_space.contains(obs)
        if term or trunc:
            env.reset()


def test_masks_are_feasible_and_cover_the_rule():
    env = gym.make("WholeArmGrasp-v0", physics="model").unwrapped
    env.reset(seed=0)
    mask = env.action_masks()
    assert mask.dtype == bool and mask.shape == (16,)
    assert set(np.flatnonzero(mask)) == {mode_index("-R-R"), mode_index("-S-R")}
    loose = gym.make("WholeArmGrasp-v0", physics="model", mask_forces=False).unwrapped
    loose.reset(seed=0)
    assert set(np.flatnonzero(loose.action_masks())) == {0, 2, 8}
    # a masked-out mode fails at t_j with the force condition named
    _, r, term, _, info = env.step(_act("-R-S", 0.5))
    assert term and not info["is_success"] and "friction" in info["failure"]
    assert info["penalty"] == env.failure_penalty


def test_failing_early_never_pays():
    env = gym.make("WholeArmGrasp-v0").unwrapped
    env.reset(seed=0)
    _, r_fail, term, _, _ = env.step(_act("-R-S", 0.5))
    assert term
    env.reset(seed=0)
    _, r_ok, term, _, info = env.step(ROLL)
    assert term and info["is_success"]
    assert r_fail < r_ok
    # the penalty bounds every successful episode's cost: all joints at the torque limit
    assert env.failure_penalty == pytest.approx(4 * env.torque_limit**2 * env.task.t_goal)
    assert info["cost"] < env.failure_penalty


def test_info_keys_are_stable():
    env = gym.make("WholeArmGrasp-v0", physics="model")
    _, info0 = env.reset(seed=0)
    _, _, _, _, info1 = env.step(_act("-R-R", 0.3))
    _, _, _, _, info2 = env.step(_act("-R-S", 0.0))
    assert set(info0) == set(info1) == set(info2)
    assert info1["physics"] == "model"


@pytest.mark.parametrize("modes", [[("-R-R", 1.0)], [("-R-R", 0.4737), ("-R-S", 1.0)]])
def test_model_and_pybullet_agree(modes):
    """In PyBullet, feasible plans end within 5 mm / 1 deg of the plan, cost within 10 %."""
    env = gym.make("WholeArmGrasp-v0").unwrapped
    env.reset(seed=0)
    planned = executed = 0.0
    for m, u in modes:
        _, _, term, _, info = env.step(_act(m, u))
        planned += info["planned_cost"]
        executed += info["cost"]
    assert term and info["is_success"], info["failure"]
    assert info["pose_error_mm"] < 5.0 and info["pose_error_deg"] < 1.0
    assert abs(executed - planned) <= 0.10 * planned


def test_render_rgb_array_shows_the_mode():
    env = gym.make(
        "WholeArmGrasp-v0", physics="model", render_mode="rgb_array", render_size=(320, 240)
    )
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (240, 320, 3)
    env.step(_act("-S-R", 0.05))
    assert env.unwrapped.mode.text == "-S-R"
    frame2 = env.render()
    assert not np.array_equal(frame, frame2)
    r, g, b = (frame2[..., i].astype(int) for i in range(3))
    orange = (r > 120) & (r - b > 80) & (g > b)  # the sliding colour, shaded
    r0, g0, b0 = (frame[..., i].astype(int) for i in range(3))
    assert orange.sum() > 100 and ((r0 > 120) & (r0 - b0 > 80) & (g0 > b0)).sum() == 0
    env.close()


def test_export_trajectory(tmp_path):
    env = gym.make("WholeArmGrasp-v0").unwrapped
    env.reset(seed=0)
    env.step(_act("-R-R", 0.4))
    env.step(_act("-R-R", 1.0))
    path = tmp_path / "episode.csv"
    write_episode_csv(env, path)
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    extra = (
        ["x_exec", "z_exec", "phi_exec"]
        + [f"touch{i}" for i in range(1, 5)]
        + [f"slide{i}" for i in range(1, 5)]
    )
    assert header == trajectory_columns() + extra
    assert len(lines) - 1 == sum(len(s.plan.t) for s in env.segments)
    row = dict(zip(header, lines[-1].split(",")))
    assert abs(float(row["z_exec"]) - 0.15) < 0.005 and row["touch2"] == "1"


def test_randomized_family_is_seeded():
    env = gym.make("WholeArmGraspRandom-v0", physics="model").unwrapped
    env.reset(seed=3)
    t1 = env.task
    env.reset(seed=3)
    assert env.task == t1
    env.reset(seed=4)
    assert env.task != t1
    env.reset(options={"task_seed": 0})
    t0 = env.task
    default = gym.make("WholeArmGrasp-v0", physics="model").unwrapped
    default.reset(options={"task_seed": 0})
    assert default.task == t0 and t0 != wag_gym.DEFAULT_TASK
    default.reset(seed=0)
    assert default.task == wag_gym.DEFAULT_TASK
    with pytest.raises(ValueError, match="unknown reset options"):
        default.reset(options={"tsak_seed": 1})
