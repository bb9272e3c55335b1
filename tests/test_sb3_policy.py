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


@pytest.mark.parametrize("gain", [1.0, 300.0, 0.0])
def test_forward_pass_equals_predict(model, gain):
    """Untrained logits (near ties), decisive ones, and exact ties (all logits equal)."""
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
