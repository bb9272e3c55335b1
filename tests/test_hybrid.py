"""HybridPPO (agents.hybrid): the distribution against a hand computation, masks, save/load,
seeding, the toy's optimum, and smoke runs on the real parameterized ids (physics="model").

The whole module runs in about 20 s on one core (the toy optimum is the longest, ~8 s).
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium import spaces

from agents.hybrid import HybridDistribution, HybridPPO
from agents.hybrid.toy import ToyHybridEnv, score_model, toy_score, train_toy
from wag_gym.envs.encodings import (
    ParameterizedActions,
    decode_hybrid,
    hybrid_box,
    hybrid_box_dims,
)
from wag_gym.evaluation import sb3
from wag_gym.evaluation.harness import evaluate

N, D = 3, 2
LOGITS = [0.2, -0.5, 1.0]
MEANS = [[0.1, -0.3], [0.5, 0.0], [-0.2, 0.4]]
LOG_STDS = [[-0.5, 0.0], [0.3, -1.0], [-0.2, -0.7]]


def _dist(masks=None, rows: int = 1) -> HybridDistribution:
    """The distribution of the constants above (the head's output, repeated ``rows`` times)."""
    flat = torch.tensor(LOGITS + sum(MEANS, []) + sum(LOG_STDS, []), dtype=torch.float64)
    dist = HybridDistribution(N, D).proba_distribution(flat.repeat(rows, 1))
    if masks is not None:
        dist.apply_masking(masks)
    return dist


def _hand(allowed: list[int], action: tuple[int, list[float]]) -> tuple[float, float]:
    """``(log p(action), entropy)`` by hand: softmax over the allowed modes, then Gaussians."""
    z = sum(math.exp(LOGITS[k]) for k in allowed)
    pi = {k: math.exp(LOGITS[k]) / z for k in allowed}
    mode, x = action
    log_p = math.log(pi[mode])
    for j in range(D):
        mu, sigma = MEANS[mode][j], math.exp(LOG_STDS[mode][j])
        log_p += -((x[j] - mu) ** 2) / (2 * sigma**2) - math.log(sigma * math.sqrt(2 * math.pi))
    gauss = {k: sum(0.5 * math.log(2 * math.pi * math.e) + s for s in LOG_STDS[k]) for k in pi}
    entropy = -sum(p * math.log(p) for p in pi.values()) + sum(pi[k] * gauss[k] for k in pi)
    return log_p, entropy


@pytest.mark.parametrize(("masks", "allowed"), [(None, [0, 1, 2]), ([[True, False, True]], [0, 2])])
def test_log_prob_and_entropy_equal_the_hand_computation(masks, allowed):
    dist = _dist(masks)
    for mode in allowed:
        x = [0.7, -1.4]
        log_p, entropy = _hand(allowed, (mode, x))
        action = torch.tensor([[float(mode), *x]], dtype=torch.float64)
        assert dist.log_prob(action).item() == pytest.approx(log_p, abs=1e-9)
        assert dist.entropy().item() == pytest.approx(entropy, abs=1e-9)


def test_only_the_chosen_modes_gaussian_enters_the_log_prob():
    dist = _dist()
    action = torch.tensor([[2.0, 0.3, 0.3]], dtype=torch.float64)
    before = dist.log_prob(action)
    dist.mean = dist.mean.clone()
    dist.mean[:, :2] += 5.0  # the other modes' means move: nothing changes
    assert torch.equal(dist.log_prob(action), before)
    dist.mean[:, 2] += 0.1
    assert not torch.equal(dist.log_prob(action), before)


def test_masked_modes_are_never_sampled():
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    rows = 4000
    masks = rng.random((rows, N)) < 0.5
    masks[np.arange(rows), rng.integers(N, size=rows)] = True
    dist = _dist(masks, rows)
    for actions in (dist.sample(), dist.mode()):
        modes = actions[:, 0].long().numpy()
        assert masks[np.arange(rows), modes].all()
    sampled = dist.sample()[:, 0].long().numpy()
    assert set(np.unique(sampled)) == {0, 1, 2}  # every mode is drawn where allowed

    # the policy of a model, on the toy's masks: 3000 draws, none masked
    model = HybridPPO("MlpPolicy", ToyHybridEnv(), n_steps=64, batch_size=64, seed=0)
    env = ToyHybridEnv()
    for subset in ((0,), (1, 3), (0, 2, 3)):
        obs, _ = env.reset(options={"available": subset})
        batch = torch.as_tensor(np.repeat(obs[None], 1000, axis=0))
        with torch.no_grad():
            actions, _, _ = model.policy(
                batch, action_masks=np.repeat(env.action_masks()[None], 1000, 0)
            )
        assert set(actions[:, 0].long().tolist()) <= set(subset)


def test_flat_layout_round_trip_and_errors():
    native = gym.make("WholeArmGraspDexterous-v0", physics="model").action_space
    param = ParameterizedActions(gym.make("WholeArmGraspParam-v0", physics="model")).action_space
    assert hybrid_box(native) == spaces.Box(
        np.array([0, -1, -1], np.float32), np.array([15, 1, 1], np.float32)
    )
    assert hybrid_box_dims(hybrid_box(native)) == (16, 2)
    mode, params = decode_hybrid([3.0, -1.0, 0.5], native)
    assert mode == 3 and np.allclose(params, [0.0, 0.5]) and native.contains((mode, params))
    mode, per_mode = decode_hybrid([15, 2.0], param)  # clipped to the Box
    assert mode == 15 and len(per_mode) == 16 and param.contains((mode, per_mode))
    assert per_mode[15][0] == 1.0
    with pytest.raises(ValueError, match=r"invalid action .*shape \(3,\).*\[0, 16\)"):
        decode_hybrid([16.0, 0.0, 0.0], native)
    with pytest.raises(ValueError, match="invalid action"):
        decode_hybrid([0.0, np.nan, 0.0], native)
    with pytest.raises(ValueError, match=r"not a hybrid action space: Discrete\(80\)"):
        hybrid_box(spaces.Discrete(80))
    with pytest.raises(ValueError, match="not a flat hybrid layout"):
        hybrid_box_dims(spaces.Box(-1, 1, (17,)))
    env = gym.make("WholeArmGraspDiscrete-v0", physics="model")
    with pytest.raises(ValueError, match=r"HybridPPO needs a hybrid action space.*Discrete\(80\)"):
        HybridPPO("MlpPolicy", env)


def test_save_load_round_trip_gives_identical_predictions(tmp_path):
    model = train_toy("hybrid", 256, seed=1)
    model.save(tmp_path / "model.zip")
    loaded = HybridPPO.load(tmp_path / "model.zip", device="cpu")
    assert loaded.action_space == model.action_space
    assert type(loaded.policy).__name__ == "HybridPolicy"
    for a, b in zip(model.policy.state_dict().values(), loaded.policy.state_dict().values()):
        assert torch.equal(a, b)
    env = ToyHybridEnv()
    for subset in ((0,), (1, 2), (0, 1, 2, 3)):
        obs, _ = env.reset(options={"available": subset})
        masks = env.action_masks()
        for deterministic in (True, False):
            torch.manual_seed(7)
            want = model.predict(obs, deterministic=deterministic, action_masks=masks)[0]
            torch.manual_seed(7)
            got = loaded.predict(obs, deterministic=deterministic, action_masks=masks)[0]
            assert np.array_equal(got, want)
    assert score_model(loaded) == score_model(model)


def test_two_trainings_with_the_same_seed_are_identical():
    """A smoke training of a few hundred steps on the toy, twice."""
    a, b = train_toy("hybrid", 512, seed=3), train_toy("hybrid", 512, seed=3)
    assert a.num_timesteps == b.num_timesteps == 512
    for x, y in zip(a.policy.parameters(), b.policy.parameters()):
        assert torch.equal(x, y)
    c = train_toy("hybrid", 512, seed=4)
    assert not all(torch.equal(x, y) for x, y in zip(a.policy.parameters(), c.policy.parameters()))


def test_hybrid_ppo_finds_the_toy_optimum_and_the_box_encoding_does_worse():
    """The headline of results/hybrid_toy/table.md, seed 0: 5000 steps each."""
    hybrid = score_model(train_toy("hybrid", 5000, seed=0))
    box = score_model(train_toy("box", 5000, seed=0))
    assert hybrid.right_choice_rate == 1.0 and hybrid.optimal_rate >= 0.9
    assert hybrid.max_param_error <= 0.05
    assert box.optimal_rate < hybrid.optimal_rate - 0.2
    assert box.mean_regret > 5 * hybrid.mean_regret


def test_toy_optimum_and_errors():
    env = ToyHybridEnv()
    env.reset(options={"available": [1, 3]})
    assert env.optimum() == (1, 0.85, 0.85)
    best = toy_score(lambda obs, e: (e.optimum()[0], np.array([e.optimum()[1]])), env)
    assert best.optimal_rate == 1.0 and best.mean_regret == pytest.approx(0.0, abs=1e-6)
    env.reset(options={"available": [2]})
    *_, info = env.step((0, np.array([0.15], np.float32)))  # a masked choice fails
    assert info["regret"] == pytest.approx(1.7) and not info["is_success"]
    with pytest.raises(ValueError, match="available must be a non-empty set"):
        env.reset(options={"available": [7]})
    with pytest.raises(ValueError, match="invalid action"):
        env.step((0, np.array([1.5])))
    with pytest.raises(ValueError, match="rewards and targets"):
        ToyHybridEnv(rewards=(1.0, 1.0), targets=(0.1, 0.2))


def test_smoke_on_the_real_parameterized_ids_through_the_harness(tmp_path):
    """A few dozen steps on WholeArmGraspParam-v0; the saved run is shipped, loaded by the
    harness and evaluated on the native id; a dexterous (redundancy) model's decoded native
    action equals what the parameterized wrapper decodes."""
    from agents.runs import checkpoint_info
    from agents.ship import ship_run

    env = gym.make("WholeArmGraspParam-v0", physics="model")
    model = HybridPPO("MlpPolicy", env, n_steps=16, batch_size=16, n_epochs=2, seed=0)
    model.learn(48)
    assert model.num_timesteps == 48
    config = {"algo": "hybrid_ppo", "env_id": "WholeArmGraspParam-v0", "seed": 0}
    sb3.save_run(tmp_path / "run", model, config)
    assert checkpoint_info(tmp_path / "run" / "model.zip") == ("hybrid_ppo", 48)
    shipped = ship_run(tmp_path / "run", tmp_path / "pretrained")
    policy = sb3.load_agent(shipped)
    assert policy.encoding == "hybrid" and policy.maskable and not policy.redundancy
    records = evaluate(policy, "WholeArmGrasp-v0", [None, 0], physics="model")
    assert all(r.n_segments >= 1 for r in records)

    dexterous = gym.make("WholeArmGraspDexterousParam-v0", physics="model")
    model = HybridPPO("MlpPolicy", dexterous, n_steps=16, batch_size=16, seed=0)
    policy = sb3.SB3Policy(model)
    assert policy.encoding == "hybrid" and policy.redundancy
    obs, _ = dexterous.reset(seed=0)
    native = policy.act(obs, dexterous.unwrapped)
    flat = model.predict(obs, deterministic=True, action_masks=dexterous.unwrapped.action_masks())
    wrapped = dexterous.get_wrapper_attr("action")(decode_hybrid(flat[0], dexterous.action_space))
    assert native[0] == wrapped[0] and np.allclose(native[1], wrapped[1])
    assert native[1].shape == (2,) and dexterous.unwrapped.action_masks()[native[0]]
    dexterous.close()
    env.close()


def test_hybrid_ppo_is_registered_by_the_agents_package():
    spec = sb3.ALGOS["hybrid_ppo"]
    assert spec.cls is HybridPPO and spec.env_ids == sb3.HYBRID_IDS
    assert sb3.register_algo(spec) is spec  # idempotent
    with pytest.raises(ValueError, match="already registered"):
        sb3.register_algo(sb3.AlgoSpec("hybrid_ppo", "x", "Y", ()))
