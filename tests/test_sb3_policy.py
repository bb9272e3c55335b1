"""SB3Policy's direct forward pass of a deterministic MaskablePPO gives ``predict``'s actions."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

from wag_gym.evaluation.harness import evaluate
from wag_gym.evaluation.sb3 import SB3Policy


@pytest.fixture(scope="module")
def model():
    from sb3_contrib import MaskablePPO

    env = gym.make("WholeArmGraspDiscrete-v0", physics="model")
    return MaskablePPO("MlpPolicy", env, n_steps=16, batch_size=16, seed=0)


def _predict(model, obs, masks):
    return model.predict(obs, deterministic=True, action_masks=masks)[0]


def _distribution_probs(model, obs, masks):
    """The probabilities of sb3-contrib's own masked distribution at ``obs``."""
    with torch.no_grad():
        x, _ = model.policy.obs_to_tensor(obs)
        return model.policy.get_distribution(x, action_masks=masks).distribution.probs.numpy()[0]


@pytest.mark.parametrize("gain", [1.0, 300.0, 0.0])
def test_forward_pass_equals_predict(model, gain):
    """Untrained logits (near ties), decisive ones, and exact ties (all logits equal): the same
    mode as ``predict`` and, bit for bit, the probabilities of the policy's own masked
    distribution (what a search ranks the actions by)."""
    policy = SB3Policy(model)
    assert policy._forward
    net = model.policy.action_net
    saved = [p.detach().clone() for p in net.parameters()]
    rng = np.random.default_rng(0)
    space = model.observation_space
    n = model.action_space.n
    try:
        with torch.no_grad():
            for p in net.parameters():
                p.mul_(gain)
        for _ in range(300):
            obs = rng.uniform(space.low, space.high).astype(np.float32)
            masks = rng.random(n) < rng.uniform(0.05, 1.0)
            masks[rng.integers(n)] = True
            got, want = policy._masked_mode(obs, masks), _predict(model, obs, masks)
            assert got == want and got.shape == want.shape and got.dtype == want.dtype
            probs = policy._masked_probs(obs, masks)
            assert np.array_equal(probs, _distribution_probs(model, obs, masks))
    finally:
        with torch.no_grad():
            for p, s in zip(net.parameters(), saved):
                p.copy_(s)


def test_episodes_are_the_same_with_and_without_predict(model):
    fast, slow = SB3Policy(model), SB3Policy(model)
    slow._forward = False
    assert not SB3Policy(model, deterministic=False)._forward
    seeds = [None, 0, 1, 2]
    for env_id in ("WholeArmGraspDiscrete-v0", "WholeArmGrasp-v0"):
        a = evaluate(fast, env_id, seeds, physics="model")
        b = evaluate(slow, env_id, seeds, physics="model")
        assert [(r.modes, r.switch_times, r.cost) for r in a] == [
            (r.modes, r.switch_times, r.cost) for r in b
        ]


def test_agents_of_the_redundancy_encodings_act_on_the_native_env(tmp_path):
    """Discrete(16 K L) with null levels and Box(18,): the decoded native action carries
    null_motion, equal to what the env's own wrapper decodes, and a saved run reloads with its
    levels."""
    from sb3_contrib import MaskablePPO
    from stable_baselines3 import A2C

    from wag_gym.evaluation.sb3 import load_agent, save_run

    disc = gym.make("WholeArmGraspDexterousDiscrete-v0", physics="model")
    box = gym.make("WholeArmGraspDexterousBox-v0", physics="model")
    levels = disc.get_wrapper_attr("null_levels")
    masked = MaskablePPO("MlpPolicy", disc, n_steps=16, batch_size=16, seed=0)
    policies = [
        (SB3Policy(masked, null_levels=tuple(levels)), disc),
        (SB3Policy(A2C("MlpPolicy", box, n_steps=8, seed=0)), box),
    ]
    for policy, env in policies:
        obs, _ = env.reset(seed=0)
        base = env.unwrapped
        native = policy.act(obs, base)
        assert native[1].shape == (2,) and -1.0 <= native[1][1] <= 1.0
        raw = policy.model.predict(
            obs,
            deterministic=True,
            **({"action_masks": env.get_wrapper_attr("action_masks")()} if policy.maskable else {}),
        )[0]
        wrapped = env.get_wrapper_attr("action")(raw)
        assert wrapped[0] == native[0] and np.array_equal(wrapped[1], native[1])
        records = evaluate(policy, "WholeArmGraspDexterous-v0", [0], physics="model")
        assert records[0].n_segments >= 1
    config = {"algo": "maskable_ppo", "env_id": "WholeArmGraspDexterousDiscrete-v0", "seed": 0}
    save_run(tmp_path, masked, config)
    assert load_agent(tmp_path).null_levels == tuple(levels)
    disc.close()
    box.close()
