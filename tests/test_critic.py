"""The critic of an agent's decisions learned from a search's branches (agents.critic) and the
study that collects its data (experiments.segment_critic)."""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest
import torch as th
import yaml

from agents.critic import CriticFilter, SegmentCritic, fit_critic, load_critic
from baselines.policies import GuidedPolicy
from wag_gym.envs.encodings import encode_discrete
from wag_gym.evaluation.sb3 import AgentEnsemble, load_agent

ENV = "WholeArmGraspDexterous-v0"


@pytest.fixture(scope="module")
def shipped():
    from agents import PRETRAINED_DIR

    return load_agent(PRETRAINED_DIR / "WholeArmGraspDexterousDiscrete-v0", name="shipped")


def _index(agent, action) -> int:
    mode, params = action
    level = float(params[1]) if len(params) > 1 else 0.0
    return encode_discrete(int(mode), float(params[0]), agent.bins, level, agent.null_levels)


def _vetoing(agent, n_obs: int, doubted: set[int]) -> SegmentCritic:
    """A critic sure that exactly the actions ``doubted`` fail, whatever the observation."""
    critic = SegmentCritic(n_obs, 16 * agent.bins * len(agent.null_levels), net_arch=[4])
    last = critic.net[-1]
    with th.no_grad():
        last.weight.zero_()
        last.bias.fill_(-20.0)
        for a in doubted:
            last.bias[a] = 20.0
    return critic


def test_fit_critic_learns_a_rule_of_the_observation_per_action():
    """Action 1 fails when obs[0] > 0, action 2 never, action 0 always: the critic recovers all
    three on fresh observations."""
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(600, 5)).astype(np.float32)
    idx = np.repeat(np.arange(600), 3)
    act = np.tile([0, 1, 2], 600)
    failed = np.where(act == 0, True, np.where(act == 1, obs[idx, 0] > 0, False))
    critic, losses = fit_critic(obs, idx, act, failed, n_actions=3, net_arch=[32], epochs=60,
                                batch_size=256, learning_rate=3e-3)  # fmt: skip
    assert losses[-1] < 0.3 * losses[0]
    fresh = rng.normal(size=(200, 5)).astype(np.float32)
    p = np.array([critic.fail_probs(o) for o in fresh])
    assert (p[:, 0] > 0.5).mean() > 0.98 and (p[:, 2] < 0.5).mean() > 0.98
    assert ((p[:, 1] > 0.5) == (fresh[:, 0] > 0)).mean() > 0.9


def test_a_fit_is_a_pure_function_of_its_seed_and_survives_saving(tmp_path):
    rng = np.random.default_rng(1)
    obs = rng.normal(size=(50, 4)).astype(np.float32)
    idx, act = np.arange(50), rng.integers(0, 6, 50)
    failed = obs[:, 1] > 0
    a, la = fit_critic(obs, idx, act, failed, n_actions=6, net_arch=[8], epochs=3, seed=3)
    b, lb = fit_critic(obs, idx, act, failed, n_actions=6, net_arch=[8], epochs=3, seed=3)
    c, _ = fit_critic(obs, idx, act, failed, n_actions=6, net_arch=[8], epochs=3, seed=4)
    assert la == lb and np.array_equal(a.fail_probs(obs[0]), b.fail_probs(obs[0]))
    assert not np.array_equal(a.fail_probs(obs[0]), c.fail_probs(obs[0]))
    loaded = load_critic(a.save(tmp_path / "critic", info={"seed": 3}))
    assert np.array_equal(loaded.fail_probs(obs[7]), a.fail_probs(obs[7]))
    assert loaded.info == {"seed": 3}


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"observations": np.zeros((0, 3))}, "non-empty and aligned"),
        ({"actions": np.array([0, 9])}, r"actions must lie in \[0, 4\), got 0..9"),
        ({"state_index": np.array([0, 5])}, r"state_index must lie in \[0, 2\), got 0..5"),
        ({"epochs": 0}, "epochs must be an integer >= 1, got 0"),
        ({"learning_rate": float("nan")}, "learning_rate must be a finite number > 0"),
    ],
)
def test_fit_critic_refuses_bad_data_by_name(kwargs, match):
    data = {"observations": np.zeros((2, 3)), "state_index": np.array([0, 1]),
            "actions": np.array([0, 1]), "failed": np.array([True, False]),
            "n_actions": 4}  # fmt: skip
    with pytest.raises(ValueError, match=match):
        fit_critic(**{**data, **kwargs})


def test_the_critic_refuses_a_bad_observation_and_a_missing_directory(tmp_path):
    critic = SegmentCritic(3, 4, net_arch=[2])
    with pytest.raises(ValueError, match="finite observation of length 3, got shape \\(2,\\)"):
        critic.fail_probs(np.zeros(2))
    with pytest.raises(ValueError, match="finite observation"):
        critic.fail_probs(np.array([0.0, np.nan, 1.0]))
    with pytest.raises(ValueError, match="is not a saved critic"):
        load_critic(tmp_path)


def test_the_filter_puts_the_doubted_actions_last_in_the_agents_order(shipped):
    env = gym.make(ENV, physics="model").unwrapped
    obs, _ = env.reset(options={"task_seed": 4})
    plain = shipped.action_ranking(obs, env)
    doubted = {_index(shipped, a) for a in plain[:2]}  # the agent's two likeliest
    filtered = CriticFilter(shipped, _vetoing(shipped, len(obs), doubted)).action_ranking(obs, env)
    assert [_index(shipped, a) for a in filtered] == [
        _index(shipped, a) for a in plain[2:] + plain[:2]
    ]
    nobody = CriticFilter(shipped, _vetoing(shipped, len(obs), set()))
    assert [_index(shipped, a) for a in nobody.action_ranking(obs, env)] == [
        _index(shipped, a) for a in plain
    ]
    everyone = {_index(shipped, a) for a in plain}
    assert _index(shipped, CriticFilter(shipped, _vetoing(shipped, len(obs), everyone))
                  .act(obs, env)) == _index(shipped, plain[0])  # fmt: skip


def test_within_reorders_only_the_agents_first_actions(shipped):
    """within=3: the agent's three likeliest, the trusted first, then every other action in the
    agent's order; a doubted action outside them changes nothing; all doubted: the agent's."""
    env = gym.make(ENV, physics="model").unwrapped
    obs, _ = env.reset(options={"task_seed": 4})
    plain = [_index(shipped, a) for a in shipped.action_ranking(obs, env)]
    n_obs = len(obs)

    def ranked(doubted):
        critic = _vetoing(shipped, n_obs, set(doubted))
        return [_index(shipped, a) for a in CriticFilter(shipped, critic, within=3)
                .action_ranking(obs, env)]  # fmt: skip

    assert ranked([plain[0]]) == [plain[1], plain[2], plain[0], *plain[3:]]
    assert ranked([plain[0], plain[2]]) == [plain[1], plain[0], plain[2], *plain[3:]]
    assert ranked([plain[4]]) == plain
    assert ranked(plain[:3]) == plain
    assert CriticFilter(shipped, _vetoing(shipped, n_obs, set()), within=3).name == (
        "shipped + critic (within top 3)"
    )
    with pytest.raises(ValueError, match="within must be None or an integer >= 1, got 0"):
        CriticFilter(shipped, SegmentCritic(3, 240), within=0)


def test_the_filter_guides_a_search_and_wraps_an_ensemble(shipped):
    """A filtered agent guides GuidedPolicy; a critic that doubts the agent's own first action
    makes the top-1 search replay the agent's second choice; an ensemble is filtered too."""
    env = gym.make(ENV, physics="model").unwrapped
    obs, _ = env.reset(options={"task_seed": 4})
    first, second = shipped.action_ranking(obs, env)[:2]
    critic = _vetoing(shipped, len(obs), {_index(shipped, first)})
    guided = GuidedPolicy(CriticFilter(shipped, critic), max_evaluations=1, top_k=1)
    guided.reset(env)
    assert guided.result.n_evaluations == 1
    assert _index(shipped, guided.act(obs, env)) == _index(shipped, second)
    ensemble = AgentEnsemble([shipped, shipped])
    assert _index(shipped, CriticFilter(ensemble, critic).act(obs, env)) == _index(shipped, second)


def test_the_filter_refuses_what_it_cannot_rank(shipped):
    from baselines.policies import FixedPolicy

    with pytest.raises(ValueError, match="CriticFilter needs a deterministic MaskablePPO"):
        CriticFilter(FixedPolicy(), SegmentCritic(3, 240))
    with pytest.raises(ValueError, match="rates 7 actions, the agent's encoding has 240"):
        CriticFilter(shipped, SegmentCritic(3, 7))
    with pytest.raises(ValueError, match="threshold must be a probability in \\(0, 1\\], got 0"):
        CriticFilter(shipped, SegmentCritic(3, 240), threshold=0)


def test_branch_unit_records_the_searchs_children_as_encoded_actions():
    from experiments.segment_critic import branch_unit

    spec = {"env_id": "WholeArmGraspDexterousDiscrete-v0", "max_evaluations": 30,
            "source": "tier", "seed": 4}  # fmt: skip
    row = branch_unit(spec)
    assert len(row["samples"]) == row["n_evaluations"] == 30
    assert len(row["obs"]) >= 1 and all(len(o) == 37 for o in row["obs"])
    states, actions, failed = np.array(row["samples"]).T
    assert set(states) <= set(range(len(row["obs"]))) and actions.max() < 240
    assert set(failed) <= {0, 1} and 0 < failed.sum() < len(failed)
    again = branch_unit(spec)
    assert {**again, "wall_time": 0} == {**row, "wall_time": 0}  # a pure function of the task


def test_the_study_quick_run_writes_its_table(tmp_path):
    from experiments.segment_critic import main

    out, runs = tmp_path / "out", tmp_path / "runs"
    assert main(["--quick", "--out", str(out), "--runs", str(runs), "--no-progress"]) == 0
    table = (out / "table.md").read_text()
    assert "| seed 0, held-out |" in table and "+ critic + lookahead 3 |" in table
    assert "+ critic (within top 3) + lookahead 3 |" in table
    assert load_critic(runs / "seed_0").n_actions == 240


def test_a_benchmark_agent_entry_takes_a_critic(tmp_path):
    from agents import PRETRAINED_DIR
    from experiments.benchmark import _policy, describe_entry, episode_units, load_benchmark_config

    critic_dir = SegmentCritic(37, 240, net_arch=[4]).save(tmp_path / "critic")
    run = PRETRAINED_DIR / "WholeArmGraspDexterousDiscrete-v0"
    config = tmp_path / "critic.yaml"
    entry = f"{{name: filtered, kind: agent, params: {{run: {run}, critic: {critic_dir}"
    config.write_text(f"env: {ENV}\npolicies:\n  - {entry}, lookahead: 5, top_k: 2}}}}\n")
    cfg = load_benchmark_config(config)
    (e,) = cfg["policies"]
    policy = _policy(e, None)
    assert isinstance(policy, GuidedPolicy) and isinstance(policy.agent, CriticFilter)
    assert policy.name == "filtered" and "behind the critic" in describe_entry(e)
    (unit, *_) = episode_units(cfg)
    assert len(unit.args[0]["critic_sha256"]) == 64
    config.write_text(f"env: {ENV}\npolicies:\n  - {{name: f, kind: agent, params: {{run: {run}, "
                      f"critic: 3}}}}\n")  # fmt: skip
    with pytest.raises(ValueError, match="critic of 'f' must be a critic's directory"):
        load_benchmark_config(config)


@pytest.mark.parametrize(
    ("line", "match"),
    [
        ("wide_seeds: [150, 300]", "overlap the reachable-set study's draws"),
        ("threshold: 1.5", r"threshold must be a probability in \(0, 1\], got 1.5"),
        ("critic_seeds: []", "critic_seeds must be a non-empty list"),
        ("agents: [[one]]", "agents must list run directories or lists of two or more"),
        ("guided: [{top_k: 3}]", "guided must list mappings with lookahead"),
        ("filters: [{width: 3}]", "filters must list mappings with optionally within"),
    ],
)
def test_the_study_refuses_a_bad_config_by_name(tmp_path, capsys, line, match):
    from experiments.segment_critic import DEFAULT_CONFIG, main

    cfg = yaml.safe_load(DEFAULT_CONFIG.read_text())
    cfg.update(yaml.safe_load(line))
    config = tmp_path / "bad.yaml"
    config.write_text(yaml.safe_dump(cfg))
    assert main(["--config", str(config), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    assert re.search(match, capsys.readouterr().err)
