"""The agent with lookahead: an agent's action ranking guiding the decision search."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from baselines.policies import FixedPolicy, GuidedPolicy
from baselines.search import _fraction_action, decision_search, redundant
from wag_gym.envs.encodings import decode_discrete, native_action_of
from wag_gym.evaluation.harness import evaluate
from wag_gym.evaluation.policy import native_action
from wag_gym.evaluation.sb3 import AgentEnsemble, SB3Policy, load_agent
from wag_gym.modes import decode_mode

ENV = "WholeArmGraspDexterous-v0"


@pytest.fixture(scope="module")
def shipped():
    from agents import PRETRAINED_DIR

    return load_agent(PRETRAINED_DIR / "WholeArmGraspDexterousDiscrete-v0", name="shipped")


@pytest.fixture(scope="module")
def mismatch_agent():
    from agents import PRETRAINED_DIR

    return load_agent(PRETRAINED_DIR / "WholeArmGraspDexterousMismatchDiscrete-v0", name="other")


def _same(a, b) -> bool:
    return int(a[0]) == int(b[0]) and np.array_equal(a[1], b[1])


def test_the_ranking_is_every_allowed_action_most_probable_first(shipped):
    env = gym.make(ENV, physics="model").unwrapped
    obs, _ = env.reset(options={"task_seed": 4})
    masks = np.repeat(env.action_masks(), shipped.bins * len(shipped.null_levels))
    probs = shipped._masked_probs(obs, masks)
    ranking = shipped.action_ranking(obs, env)
    assert len(ranking) == int(masks.sum())
    assert _same(ranking[0], shipped.act(obs, env))  # the agent's own action first
    # the ranking's probabilities, looked up by decoding every allowed index, never increase
    index = {}
    for a in np.flatnonzero(masks):
        action = native_action_of(*decode_discrete(int(a), shipped.bins, shipped.null_levels))
        index[(int(action[0]), *map(float, action[1]))] = a
    ranked = [probs[index[(int(r[0]), *map(float, r[1]))]] for r in ranking]
    assert all(x >= y for x, y in zip(ranked, ranked[1:]))
    assert len(index) == len(ranking)


def test_a_ranking_in_the_grid_order_is_the_search_over_those_actions():
    """The ranking hook with the canonical order of ``fractions`` gives the same search."""
    env = gym.make(ENV, physics="model").unwrapped
    env.reset(options={"task_seed": 17})
    fractions = [1.0, 0.75, 0.5, 0.25, 0.0]
    levels = [-1.0, 0.0, 1.0]

    def canonical(twin):
        out = []
        for i in np.flatnonzero(twin.action_masks()):
            mode = decode_mode(int(i), twin.contacts)
            for u in [None] if twin.continuing else fractions:
                for level in levels if redundant(mode) else [0.0]:
                    if u is None:
                        out.append(native_action(twin, mode, twin.task.t_goal, level))
                    else:
                        out.append(_fraction_action(twin, mode, u, level))
        return out

    want = decision_search(env, null_levels=levels, fractions=fractions, max_evaluations=400)
    got = decision_search(env, max_evaluations=400, ranking=canonical)
    assert want.found and got.found
    assert got.cost == want.cost and got.modes == want.modes and got.starts == want.starts
    assert (got.n_evaluations, got.complete) == (want.n_evaluations, want.complete)
    assert all(_same(a, b) for a, b in zip(got.actions, want.actions))


def test_with_the_agents_own_plan_it_is_the_agent(shipped):
    """On a task the agent solves alone, its first choices succeed: one evaluation per decision
    and the agent's episode."""
    alone = evaluate(shipped, ENV, [4], physics="model")[0]
    guided = GuidedPolicy(shipped, max_evaluations=50)
    (record,) = evaluate(guided, ENV, [4], physics="model")
    assert alone.success and record.success
    assert (record.modes, record.switch_times, record.cost) == (
        alone.modes, alone.switch_times, alone.cost)  # fmt: skip
    assert record.n_evaluations == alone.n_segments
    assert record.policy_planned_cost == pytest.approx(record.planned_cost)


def test_the_lookahead_solves_a_task_the_agent_alone_misses(shipped):
    """Held-out task 48: the agent alone misses; its next choices reach the goal in the model,
    and every replayed action is one the agent ranks at its state."""
    assert not evaluate(shipped, ENV, [48], physics="model")[0].success
    guided = GuidedPolicy(shipped, max_evaluations=100)
    (record,) = evaluate(guided, ENV, [48], physics="model")
    plan = guided.result
    assert record.success and plan.found and 1 < plan.n_evaluations <= 100
    assert record.planned_cost == pytest.approx(plan.cost)
    env = gym.make(ENV, physics="model").unwrapped
    obs, _ = env.reset(options={"task_seed": 48})
    for action in plan.actions:
        assert any(_same(action, r) for r in shipped.action_ranking(obs, env))
        obs, _, terminated, _, info = env.step(action)
    assert terminated and info["is_success"]


def test_without_a_plan_in_the_budget_the_agent_acts_alone(shipped):
    alone = evaluate(shipped, ENV, [48], physics="model")[0]
    guided = GuidedPolicy(shipped, max_evaluations=1)
    (record,) = evaluate(guided, ENV, [48], physics="model")
    assert not guided.result.found and not guided.result.complete
    assert (record.modes, record.switch_times) == (alone.modes, alone.switch_times)


def test_a_beam_of_one_is_the_agent_and_a_wider_one_keeps_to_its_top_actions(shipped):
    """top_k=1 searches the agent's own plan only: on task 48, which the agent misses, nothing is
    found and the agent acts alone. With top_k=5 the search finds a plan in 53 evaluations, and
    every replayed action is among the agent's five most probable at its state."""
    alone = evaluate(shipped, ENV, [48], physics="model")[0]
    one = GuidedPolicy(shipped, max_evaluations=100, top_k=1)
    (record,) = evaluate(one, ENV, [48], physics="model")
    assert not one.result.found and one.result.complete and one.name.endswith("(top 1)")
    assert (record.modes, record.switch_times) == (alone.modes, alone.switch_times)
    beam = GuidedPolicy(shipped, max_evaluations=400, top_k=5)
    (record,) = evaluate(beam, ENV, [48], physics="model")
    assert record.success and beam.result.found and beam.n_evaluations == 53
    env = gym.make(ENV, physics="model").unwrapped
    obs, _ = env.reset(options={"task_seed": 48})
    for action in beam.result.actions:
        assert any(_same(action, r) for r in shipped.action_ranking(obs, env)[:5])
        obs, _, terminated, _, info = env.step(action)
    assert terminated and info["is_success"]


def test_improve_bounds_the_branch_and_bound_after_the_beams_first_plan(shipped):
    """Task 48 with the top-5 beam: the first plan is found at 53 evaluations. The branch and
    bound with ``improve=0`` is that plan; with ``improve=20`` it solves 20 segments more and
    keeps a plan at most as dear."""
    first = GuidedPolicy(shipped, max_evaluations=400, top_k=5)
    evaluate(first, ENV, [48], physics="model")
    zero = GuidedPolicy(shipped, max_evaluations=400, top_k=5, first_found=False, improve=0)
    evaluate(zero, ENV, [48], physics="model")
    assert zero.n_evaluations == first.n_evaluations == 53
    assert all(_same(x, y) for x, y in zip(zero.result.actions, first.result.actions))
    some = GuidedPolicy(shipped, max_evaluations=400, top_k=5, first_found=False, improve=20)
    (record,) = evaluate(some, ENV, [48], physics="model")
    assert some.n_evaluations == 73 and some.name.endswith("(top 5), improving 20")
    assert record.success and some.result.cost <= first.result.cost


def test_the_discrepancy_order_spends_a_small_budget_off_the_agents_first_subtree(shipped):
    """Held-out task 8, the top-3 branch and bound of 20 segments: depth first spends them under
    the agent's first choices and keeps a plan of 90.42; the discrepancy order tries the plans
    that leave the agent's choice at one decision, then two, and keeps one of 88.09. Both
    solve the whole budget, and the cheaper plan's actions are all among the agent's top 3."""
    depth = GuidedPolicy(shipped, max_evaluations=20, top_k=3, first_found=False)
    lds = GuidedPolicy(shipped, max_evaluations=20, top_k=3, first_found=False, order="discrepancy")
    (d,) = evaluate(depth, ENV, [8], physics="model")
    (r,) = evaluate(lds, ENV, [8], physics="model")
    assert d.success and r.success and depth.n_evaluations == lds.n_evaluations == 20
    assert lds.name.endswith("(top 3), discrepancy order")
    assert lds.result.cost == pytest.approx(88.09, abs=0.01)
    assert depth.result.cost == pytest.approx(90.42, abs=0.01)
    env = gym.make(ENV, physics="model").unwrapped
    obs, _ = env.reset(options={"task_seed": 8})
    for action in lds.result.actions:
        assert any(_same(action, a) for a in shipped.action_ranking(obs, env)[:3])
        obs, _, terminated, _, info = env.step(action)
    assert terminated and info["is_success"] and env.episode_cost == lds.result.cost


def test_the_fallback_searches_the_other_first_modes_where_the_budget_finds_no_plan(shipped):
    """Held-out task 5, the top-2 branch and bound: the model refuses both of the agent's first
    actions, of its first mode, so the search ends after 2 segments, complete, without a plan.
    The fallback's second search starts with the agent's most probable action of each other
    mode; the first, sliding, reaches the goal 7 segments later, and the plan replays on the
    env to its cost. A task the first search solves (task 8) is searched as without it."""
    options = {"top_k": 2, "first_found": False, "order": "discrepancy"}
    plain = GuidedPolicy(shipped, max_evaluations=6, **options)
    fallback = GuidedPolicy(shipped, max_evaluations=6, fallback=12, **options)
    (p,) = evaluate(plain, ENV, [5], physics="model")
    (f,) = evaluate(fallback, ENV, [5], physics="model")
    assert not plain.result.found and plain.result.complete and plain.n_evaluations == 2
    assert not p.success
    assert fallback.name.endswith("(top 2), discrepancy order, fallback 12")
    assert f.success and fallback.n_evaluations == 9 and fallback.result.modes[0] == "-S-R"
    env = gym.make(ENV, physics="model").unwrapped
    obs, _ = env.reset(options={"task_seed": 5})
    ranked = shipped.action_ranking(obs, env)
    first = fallback.result.actions[0]
    assert int(ranked[0][0]) != int(first[0])  # not the agent's first mode
    assert _same(next(a for a in ranked if int(a[0]) == int(first[0])), first)
    for action in fallback.result.actions:
        obs, _, terminated, _, info = env.step(action)
    assert terminated and info["is_success"] and env.episode_cost == fallback.result.cost
    solved = [GuidedPolicy(shipped, max_evaluations=6, fallback=f, **options) for f in (None, 12)]
    records = [evaluate(g, ENV, [8], physics="model")[0] for g in solved]
    assert all(r.success for r in records) and records[0].cost == records[1].cost
    assert solved[0].n_evaluations == solved[1].n_evaluations


def test_the_zero_decision_incumbent_is_kept_where_the_agents_plans_are_dearer(shipped):
    """Held-out task 8, the top-3 branch and bound of 8 segments: the agent's cheapest plan within
    them costs 94.91. The zero-decision plan, all rolling on four equal segments (its switches at
    a third of the time left fall between the agent's time bins), costs 84.00: acted out first,
    within the budget, it is the incumbent no plan of the agent's undercuts, and the search
    returns it, the FixedPolicy episode to the last digit. With ``improve=0`` the search stops
    at it, its first plan, after its 4 segments."""
    options = {"max_evaluations": 8, "top_k": 3, "first_found": False, "order": "discrepancy"}
    plain = GuidedPolicy(shipped, **options)
    zero = GuidedPolicy(shipped, zero_decision=4, **options)
    (p,) = evaluate(plain, ENV, [8], physics="model")
    (z,) = evaluate(zero, ENV, [8], physics="model")
    (fixed,) = evaluate(FixedPolicy(4), ENV, [8], physics="model")
    assert p.success and z.success and zero.name.endswith("order, zero-decision 4")
    assert plain.result.cost == pytest.approx(94.91, abs=0.01)
    assert zero.result.cost == pytest.approx(84.00, abs=0.01) == fixed.cost
    assert (z.modes, z.switch_times, z.cost) == (fixed.modes, fixed.switch_times, fixed.cost)
    assert plain.n_evaluations == zero.n_evaluations == 8
    at_once = GuidedPolicy(shipped, zero_decision=4, improve=0, **options)  # stop at the first plan
    (a,) = evaluate(at_once, ENV, [8], physics="model")
    assert at_once.n_evaluations == 4 and a.cost == fixed.cost


def test_an_ensemble_ranks_by_its_members_mean_probability(shipped, mismatch_agent):
    """Two copies of one agent rank as the agent; two agents rank every allowed action by the
    mean of their masked probabilities, where their own second choices differ (task 48); the
    lookahead's beam of one replays the ensemble's own plan (task 4)."""
    env = gym.make(ENV, physics="model").unwrapped
    obs, _ = env.reset(options={"task_seed": 48})
    twice = AgentEnsemble([shipped, shipped])
    own = shipped.action_ranking(obs, env)
    assert all(_same(x, y) for x, y in zip(twice.action_ranking(obs, env), own, strict=True))
    pair = AgentEnsemble([shipped, mismatch_agent], name="pair")
    masks = shipped.encoding_masks(env)
    mean = (shipped.action_probs(obs, masks) + mismatch_agent.action_probs(obs, masks)) / 2
    ranked = pair.action_ranking(obs, env)
    assert len(ranked) == int(masks.sum())
    assert all(_same(x, y) for x, y in zip(ranked, shipped.rank(mean, masks), strict=True))
    seconds = [shipped.action_ranking(obs, env)[1], mismatch_agent.action_ranking(obs, env)[1]]
    assert not _same(*seconds) and _same(pair.act(obs, env), ranked[0])
    alone = evaluate(pair, ENV, [4], physics="model")[0]
    guided = GuidedPolicy(pair, max_evaluations=10, top_k=1)
    (record,) = evaluate(guided, ENV, [4], physics="model")
    assert guided.name == "pair + lookahead 10 (top 1)" and guided.result.found
    assert (record.modes, record.switch_times, record.cost) == (
        alone.modes,
        alone.switch_times,
        alone.cost,
    )


def _untrained(activation: str, seed: int, arch=(64, 64), normalized: bool = False) -> SB3Policy:
    """An untrained MaskablePPO of the dexterous discrete encoding; ``normalized``: behind
    VecNormalize statistics drawn from ``seed`` (frozen, as a loaded run's)."""
    import torch
    from sb3_contrib import MaskablePPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    env = gym.make("WholeArmGraspDexterousDiscrete-v0", physics="model")
    kwargs = {"activation_fn": getattr(torch.nn, activation), "net_arch": list(arch)}
    model = MaskablePPO(
        "MlpPolicy", env, n_steps=16, batch_size=16, seed=seed, policy_kwargs=kwargs
    )
    normalizer = None
    if normalized:
        normalizer = VecNormalize(DummyVecEnv([lambda: env]), training=False, norm_reward=False)
        rng = np.random.default_rng(seed)
        normalizer.obs_rms.mean = rng.normal(0.0, 0.5, env.observation_space.shape)
        normalizer.obs_rms.var = rng.uniform(0.05, 2.0, env.observation_space.shape)
    name = f"{activation} {seed}"
    return SB3Policy(model, name=name, obs_normalizer=normalizer, null_levels=(-1.0, 0.0, 1.0))


def test_an_ensembles_stacked_pass_is_its_members_torch_passes(shipped, mismatch_agent):
    """The ensemble's one numpy pass (StackedActors) gives each member's torch probabilities
    to float32 rounding, and the same ranking, at every decision state of a guided search
    (the shipped tanh agents: tasks 4 and 48; untrained ReLU ones, near ties, one of them
    behind VecNormalize statistics: task 4). Actors of other activations or shapes are not
    stacked: each member runs its own pass."""
    from wag_gym.evaluation.sb3 import StackedActors

    relu = [_untrained("ReLU", 0), _untrained("ReLU", 1, normalized=True)]
    env = gym.make(ENV, physics="model").unwrapped
    for members, tasks in (([shipped, mismatch_agent], (4, 48)), (relu, (4,))):
        pair = AgentEnsemble(members)
        assert isinstance(pair.stacked, StackedActors)
        states = []

        def compared(obs, masks, pair=pair, members=members, states=states):
            stacked = pair.stacked.probs(obs, masks)
            torch_passes = np.array([m.action_probs(obs, masks) for m in members])
            np.testing.assert_allclose(stacked, torch_passes, rtol=1e-5, atol=1e-7)
            mean = stacked.mean(axis=0)
            assert all(_same(x, y) for x, y in zip(pair.rank(mean, masks),
                       members[0].rank(torch_passes.mean(axis=0), masks), strict=True))  # fmt: skip
            states.append(obs)
            return mean

        pair.action_probs = compared
        for task in tasks:
            env.reset(options={"task_seed": task})
            GuidedPolicy(pair, max_evaluations=12, top_k=5, first_found=False).reset(env)
        assert len(states) >= 3 * len(tasks)  # the root and states below it
    assert AgentEnsemble([shipped, relu[0]]).stacked is None  # tanh beside ReLU
    assert AgentEnsemble([relu[0], _untrained("ReLU", 2, arch=(32, 32))]).stacked is None
    masks = np.zeros(shipped.encoding_masks(env).size, dtype=bool)
    obs = env.observe()
    assert not AgentEnsemble([shipped, mismatch_agent]).stacked.probs(obs, masks).any()
    assert AgentEnsemble([shipped, mismatch_agent], stacked=False).stacked is None
    with pytest.raises(ValueError, match="stacked must be True or False, got 'yes'"):
        AgentEnsemble([shipped, mismatch_agent], stacked="yes")


def test_an_ensemble_refuses_what_it_cannot_average(shipped):
    from stable_baselines3 import A2C

    with pytest.raises(ValueError, match="at least two agents, got 1"):
        AgentEnsemble([shipped])
    box = gym.make("WholeArmGraspDexterousBox-v0", physics="model")
    a2c = SB3Policy(A2C("MlpPolicy", box, n_steps=8, seed=0), name="a2c")
    with pytest.raises(ValueError, match="deterministic MaskablePPO of the discrete encoding, "
                                         "got 'a2c'"):  # fmt: skip
        AgentEnsemble([shipped, a2c])
    from agents import PRETRAINED_DIR

    plain = load_agent(PRETRAINED_DIR / "WholeArmGraspDiscrete-v0", name="plain")
    shown = "share the encoding: 'shipped' has 5 time bins and null levels \\(-1.0, 0.0, 1.0\\)"
    with pytest.raises(ValueError, match=shown + ", 'plain' 5 and None"):
        AgentEnsemble([shipped, plain])


def test_the_rehearsed_lookahead_replays_only_plans_pybullet_executes(shipped):
    """Task 4: the agent's own plan passes its one rehearsal and is replayed, to the goal in
    PyBullet. Task 5: every plan the 200-segment search finds in the model fails in PyBullet
    (the plain lookahead replays the first and misses), so the rehearsed one rejects each and
    the agent acts alone."""
    guided = GuidedPolicy(shipped, max_evaluations=200, rehearse=True)
    assert guided.name == "shipped + rehearsed lookahead 200"
    plain = GuidedPolicy(shipped, max_evaluations=200)
    (alone,) = evaluate(shipped, ENV, [4], physics="pybullet")
    (record,) = evaluate(guided, ENV, [4], physics="pybullet")
    assert alone.success and record.success and guided.n_rehearsals == 1
    assert (record.modes, record.switch_times, record.cost) == (
        alone.modes, alone.switch_times, alone.cost)  # fmt: skip
    (missed,) = evaluate(plain, ENV, [5], physics="pybullet")
    assert plain.result.found and not missed.success
    (record,) = evaluate(guided, ENV, [5], physics="pybullet")
    assert not guided.result.found and not record.success
    assert guided.n_rehearsals == guided.result.n_rejected >= 1
    (alone,) = evaluate(shipped, ENV, [5], physics="pybullet")
    assert (record.modes, record.switch_times) == (alone.modes, alone.switch_times)


def test_replanning_in_the_model_is_the_plan_and_in_closed_loop_starts_from_the_measured_state(
    shipped,
):
    """replan=True: in the model every decision's search, from the state the last one led to,
    continues the first plan (task 48: the same episode, one search per decision, the
    evaluations summed). In closed loop under mismatch there is one search per decision, each
    from the state PyBullet measured then."""
    once = GuidedPolicy(shipped, max_evaluations=100)
    every = GuidedPolicy(shipped, max_evaluations=100, replan=True)
    assert every.name == "shipped + lookahead 100, re-planned"
    (a,) = evaluate(once, ENV, [48], physics="model")
    (b,) = evaluate(every, ENV, [48], physics="model")
    assert a.success and b.success
    assert (b.modes, b.switch_times, b.cost) == (a.modes, a.switch_times, a.cost)
    assert len(every.results) == b.n_segments and all(r.found for r in every.results)
    assert b.n_evaluations == sum(r.n_evaluations for r in every.results)
    assert every.planned_cost == pytest.approx(once.result.cost)
    env = gym.make("WholeArmGraspDexterousMismatch-v0", physics="pybullet", feedback="fallback")
    obs, _ = env.reset(seed=1, options={"task_seed": 48})
    native = env.unwrapped
    every.reset(native)
    times, done = [], False
    while not done:
        times.append(native.t)
        obs, _, terminated, truncated, _ = env.step(every.act(obs, native))
        done = terminated or truncated
    env.close()
    # one search per decision, each from the env's time then (PyBullet's measured state); the
    # first is the open loop's search
    assert len(every.results) == len(times) == 3 and all(r.found for r in every.results)
    assert [r.starts[0] for r in every.results] == pytest.approx(times)
    assert all(_same(x, y) for x, y in zip(every.results[0].actions, once.result.actions))


def test_bad_arguments_raise_clear_errors(shipped):
    from stable_baselines3 import A2C

    with pytest.raises(ValueError, match="needs an agent with action_ranking.*FixedPolicy"):
        GuidedPolicy(FixedPolicy())
    with pytest.raises(ValueError, match="max_evaluations must be an integer >= 1, got 0"):
        GuidedPolicy(shipped, max_evaluations=0)
    with pytest.raises(ValueError, match="first_found must be True or False, got 'no'"):
        GuidedPolicy(shipped, first_found="no")
    with pytest.raises(ValueError, match="rehearse must be True or False, got 1"):
        GuidedPolicy(shipped, rehearse=1)
    with pytest.raises(ValueError, match="top_k must be an integer >= 1, got 0"):
        GuidedPolicy(shipped, top_k=0)
    with pytest.raises(ValueError, match="replan must be True or False, got 'yes'"):
        GuidedPolicy(shipped, replan="yes")
    with pytest.raises(ValueError, match="rehearse and replan exclude each other"):
        GuidedPolicy(shipped, rehearse=True, replan=True)
    with pytest.raises(ValueError, match="needs first_found=False, got improve=5 with first_f"):
        GuidedPolicy(shipped, improve=5)
    with pytest.raises(ValueError, match="improve must be an integer >= 0, got -1"):
        GuidedPolicy(shipped, first_found=False, improve=-1)
    with pytest.raises(ValueError, match="order must be one of .*, got 'best'"):
        GuidedPolicy(shipped, order="best")
    with pytest.raises(ValueError, match="fallback must be an integer >= 1, got 0"):
        GuidedPolicy(shipped, fallback=0)
    with pytest.raises(ValueError, match="zero_decision must be an integer >= 1, got 2.5"):
        GuidedPolicy(shipped, zero_decision=2.5)
    box = gym.make("WholeArmGraspDexterousBox-v0", physics="model")
    agent = SB3Policy(A2C("MlpPolicy", box, n_steps=8, seed=0))
    obs, _ = box.reset()
    with pytest.raises(ValueError, match="needs a deterministic MaskablePPO.*A2C with the box"):
        agent.action_ranking(obs, box.unwrapped)


def test_a_benchmark_agent_entry_takes_a_lookahead(tmp_path):
    from experiments.benchmark import _policy, describe_entry, load_benchmark_config

    config = tmp_path / "guided.yaml"
    entry = "{name: guided, kind: agent, params: {pretrained: WholeArmGraspDexterousDiscrete-v0"
    config.write_text(f"env: {ENV}\npolicies:\n  - {entry}, lookahead: 30}}}}\n")
    (e,) = load_benchmark_config(config)["policies"]
    policy = _policy(e, None)
    assert isinstance(policy, GuidedPolicy) and policy.max_evaluations == 30
    assert policy.name == "guided" and describe_entry(e).endswith("lookahead of 30 model segments")
    assert not policy.rehearse
    for bad, shown in (("0", "0"), ("2.5", "2.5"), ("true", "True")):
        config.write_text(f"env: {ENV}\npolicies:\n  - {entry}, lookahead: {bad}}}}}\n")
        with pytest.raises(ValueError, match=f"lookahead of 'guided' must be .*, got {shown}$"):
            load_benchmark_config(config)
    config.write_text(f"env: {ENV}\npolicies:\n  - {entry}, lookahead: 30, rehearse: true}}}}\n")
    (e,) = load_benchmark_config(config)["policies"]
    assert _policy(e, None).rehearse
    assert describe_entry(e).endswith("lookahead of 30 model segments rehearsed in PyBullet")
    config.write_text(f"env: {ENV}\npolicies:\n  - {entry}, lookahead: 30, top_k: 3}}}}\n")
    (e,) = load_benchmark_config(config)["policies"]
    assert _policy(e, None).top_k == 3
    assert describe_entry(e).endswith("model segments, the agent's top 3 actions per decision")
    lds = "lookahead: 30, order: discrepancy"
    config.write_text(f"env: {ENV}\npolicies:\n  - {entry}, {lds}}}}}\n")
    (e,) = load_benchmark_config(config)["policies"]
    assert _policy(e, None).order == "discrepancy"
    assert describe_entry(e).endswith("segments, walked by limited discrepancy search")
    both = f"{lds}, zero_decision: 4, fallback: 20"
    config.write_text(f"env: {ENV}\npolicies:\n  - {entry}, {both}}}}}\n")
    (e,) = load_benchmark_config(config)["policies"]
    policy = _policy(e, None)
    assert (policy.zero_decision, policy.fallback) == (4, 20)
    assert describe_entry(e).endswith(
        "search, the zero-decision plan of 4 segments first (the incumbent), without a plan a "
        "search of 20 more from each other first mode"
    )
    for bad, message in (("lookahead: 30, top_k: 0", "top_k of 'guided' must be an integer"),
                         ("lookahead: 30, fallback: 0", "fallback of 'guided' must be an int"),
                         ("zero_decision: 4", "zero_decision of 'guided' needs a lookahead"),
                         ("top_k: 3", "top_k of 'guided' needs a lookahead")):  # fmt: skip
        config.write_text(f"env: {ENV}\npolicies:\n  - {entry}, {bad}}}}}\n")
        with pytest.raises(ValueError, match=message):
            load_benchmark_config(config)
    config.write_text(f"env: {ENV}\npolicies:\n  - {entry}, lookahead: 30, replan: true}}}}\n")
    (e,) = load_benchmark_config(config)["policies"]
    assert _policy(e, None).replan
    assert describe_entry(e).endswith("again from the current state at every decision")
    config.write_text(
        f"env: {ENV}\npolicies:\n  - {entry}, lookahead: 30, first_found: false}}}}\n"
    )
    (e,) = load_benchmark_config(config)["policies"]
    assert not _policy(e, None).first_found
    assert describe_entry(e).endswith("the cheapest plan found within it (branch and bound)")
    config.write_text(
        f"env: {ENV}\npolicies:\n  - {entry}, lookahead: 30, first_found: false, improve: 4}}}}\n"
    )
    (e,) = load_benchmark_config(config)["policies"]
    assert _policy(e, None).improve == 4
    assert describe_entry(e).endswith("(branch and bound), at most 4 of them after the first plan")
    from agents import PRETRAINED_DIR

    runs = [str(PRETRAINED_DIR / f"WholeArmGraspDexterous{m}Discrete-v0") for m in ("", "Mismatch")]
    config.write_text(
        f"env: {ENV}\npolicies:\n  - {{name: pair, kind: agent, params: {{run: [{runs[0]}, "
        f"{runs[1]}], lookahead: 30}}}}\n"
    )
    (e,) = load_benchmark_config(config)["policies"]
    policy = _policy(e, None)
    assert isinstance(policy.agent, AgentEnsemble) and len(policy.agent.members) == 2
    assert describe_entry(e).startswith("ensemble of 2 agents (their mean probabilities)")
    for bad, message in (
        (f"run: [{runs[0]}]", "an ensemble's run must list two or more run directories"),
        ("run: [1, 2]", "an ensemble's run must list two or more run directories, got \\[1, 2\\]"),
    ):
        bad_entry = f"{{name: x, kind: agent, params: {{{bad}}}}}"
        config.write_text(f"env: {ENV}\npolicies:\n  - {bad_entry}\n")
        with pytest.raises(ValueError, match=message):
            load_benchmark_config(config)
    for bad, message in (
        ("lookahead: 30, first_found: false, improve: -1", "improve of 'guided' must be an int"),
        ("lookahead: 30, improve: 4", "improve of 'guided' bounds a branch and bound: it needs"),
        ("lookahead: 30, rehearse: 1", "rehearse of 'guided' must be true or false"),
        ("rehearse: true", "rehearse of 'guided' needs a lookahead"),
        ("lookahead: 30, replan: 2", "replan of 'guided' must be true or false"),
        ("lookahead: 30, rehearse: true, replan: true", "both rehearse and replan"),
        ("lookahead: 30, order: best", "order of 'guided' must be one of depth, discrepancy, got"),
        ("lookahead: 30, order: true", "order of 'guided' must be one of depth, discrepancy, got"),
    ):
        config.write_text(f"env: {ENV}\npolicies:\n  - {entry}, {bad}}}}}\n")
        with pytest.raises(ValueError, match=message):
            load_benchmark_config(config)
