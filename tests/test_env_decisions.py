"""The env wiring of issue 14's decisions: contact events as decisions (``event_rule="decide"``),
the null-space motion as an action parameter (``redundancy=True``) and switching on the move
(``switch_on_move=True``). The mechanics are tested in ``test_decisions``; here, that the env
reaches them, that its masks agree with the checks, and that the defaults change nothing."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import wag_gym  # noqa: F401  (registers the ids)
from wag_gym.envs import BoxActions, DiscreteActions, ParameterizedActions
from wag_gym.failures import FailureCode
from wag_gym.mechanics.feasibility import check_feasibility
from wag_gym.mechanics.inverse import inelastic_touch, switch_refusal
from wag_gym.modes import N_MODES, decode_mode, is_canonical, mode_index

# Episode costs of the model physics at commit 6f8d752 (before the decisions existed), on
# identical actions (float32 fractions, reset(seed=3)).
COMMITTED = {
    ("WholeArmGrasp-v0", "roll"): 105.83204335492444,
    ("WholeArmGrasp-v0", "plan"): 122.51110398202209,
    ("WholeArmGrasp-v0", "slide"): 128.18903756088804,
    ("WholeArmGrasp-v0", "four"): 7276.76996576245,
    ("WholeArmGraspRandom-v0", "roll"): 104.9286340585392,
    ("WholeArmGraspRandom-v0", "plan"): 7260.739359176367,
}
EPISODES = {
    "roll": [("-R-R", 1.0)],
    "plan": [("-R-R", 0.4), ("-R-R", 0.2), ("-R-S", 1.0)],
    "slide": [("-R-R", 0.4737), ("-R-S", 1.0)],  # finger 2's link 3 slides, link 2 joins
    "four": [("-R-R", 0.2), ("-R-R", 0.25), ("-R-R", 0.5), ("-S-R", 1.0)],  # fails (eq. 4)
}


def _model(**kwargs):
    return gym.make("WholeArmGrasp-v0", physics="model", **kwargs).unwrapped


def _run(env, actions, seed=3, null=None):
    """``[(obs bytes, reward, terminated, info)]`` of an episode on (mode, fraction) pairs."""
    obs, _ = env.reset(seed=seed)
    out = [(obs.tobytes(), 0.0, False, {})]
    for m, u in actions:
        params = [u] if null is None else [u, null]
        obs, r, term, _, info = env.step((mode_index(m), np.array(params, np.float32)))
        out.append((obs.tobytes(), r, term, info))
        if term:
            break
    return out


def _act(env, mode, t_next=None, null=None):
    """A native action switching at ``t_next`` (default: run to t_goal), float64 fraction."""
    u = 1.0 if t_next is None else env.fraction_for(t_next)
    return mode_index(mode), np.array([u] if null is None else [u, null])


# --- the defaults change nothing -----------------------------------------------------------


@pytest.mark.parametrize(("env_id", "name"), list(COMMITTED))
def test_defaults_reproduce_the_committed_costs(env_id, name):
    base = _run(gym.make(env_id, physics="model").unwrapped, EPISODES[name])
    assert base[-1][3]["episode_cost"] == pytest.approx(COMMITTED[env_id, name], rel=1e-12)
    explicit = gym.make(
        env_id, physics="model", event_rule="join", redundancy=False, switch_on_move=False
    ).unwrapped
    redundant = gym.make(env_id, physics="model", redundancy=True).unwrapped
    # and redundancy with null_motion 0 is the same plan, bit for bit
    for env, null in ((explicit, None), (redundant, 0.0)):
        other = _run(env, EPISODES[name], null=null)
        assert [(o, r, t) for o, r, t, _ in other] == [(o, r, t) for o, r, t, _ in base]
        assert other[-1][3]["episode_cost"] == base[-1][3]["episode_cost"]


@pytest.mark.parametrize(
    "actions", [EPISODES["roll"], [("-R-R", 0.2), ("-R-R", 0.25), ("-R-R", 0.5), ("-R-R", 1.0)]]
)
def test_decide_without_a_touch_is_the_join_rule(actions):
    """No link touches in all-rolling plans on the default task (the one segment to t_goal
    included): the stop rule changes nothing."""
    base = _run(_model(), actions)
    decide = _run(_model(event_rule="decide"), actions)
    assert [(o, r, t) for o, r, t, _ in decide] == [(o, r, t) for o, r, t, _ in base]
    assert all(i.get("touch", "") == "" for *_, i in decide)


def test_redundancy_discrete_and_box_with_zero_null_are_todays_encodings():
    plain = DiscreteActions(_model())
    red = DiscreteActions(_model(redundancy=True))
    assert plain.action_space == red.action_space == gym.spaces.Discrete(80)
    three = DiscreteActions(_model(redundancy=True), null_levels=(-0.5, 0.0, 0.5))
    assert three.action_space == gym.spaces.Discrete(240)
    for env in (plain, red, three):
        env.reset(seed=0)
    a = mode_index("-R-R") * 5 + 2  # fraction 0.5
    r_plain = plain.step(a)
    r_red = red.step(a)
    r_three = three.step(a * 3 + 1)  # the middle level: 0.0
    for other in (r_red, r_three):
        assert other[0].tobytes() == r_plain[0].tobytes() and other[1] == r_plain[1]
    native = plain.unwrapped.action_masks()
    assert np.array_equal(three.action_masks().reshape(N_MODES, 15), np.repeat(native, 15)
        .reshape(N_MODES, 15))  # fmt: skip
    box = BoxActions(_model(redundancy=True))
    assert box.action_space.shape == (18,)
    param = ParameterizedActions(_model(redundancy=True))
    assert param.action_space[1][0].shape == (2,)


# --- 1. contact events are decisions -------------------------------------------------------


@pytest.fixture(scope="module")
def touched():
    """-R-R to 1 s, then -R-S under the stop rule: finger 2's first link touches."""
    env = _model(event_rule="decide")
    env.reset(seed=0)
    env.step(_act(env, "-R-R", 1.0))
    obs, r, term, _, info = env.step(_act(env, "-R-S"))
    return env, obs, term, info


def test_a_touch_ends_the_segment_at_the_touch_time(touched):
    env, obs, term, info = touched
    assert not term and info["feasible"] and not info["failure"]
    assert env.t == pytest.approx(1.75, abs=1e-6) and env.t < env.task.t_goal
    assert env.t == env.segments[-1].plan.t[-1] == info["t"]
    assert "link 2 touched" in info["touch"] and "stops" in info["contact_events"][0]
    assert env.decisions == 2 and str(env.mode) == "-R-S" and env.contacts == (1, 2, 3)
    # the object is moving along the segment's polynomial; the touch is the plan's last instant
    plan = env.segments[-1].plan
    assert plan.stopped and np.abs(plan.q_dot[-1]).max() > 0.05
    q, q_dot, _ = env._object_state()
    assert np.array_equal(q, plan.q[-1]) and np.array_equal(q_dot, plan.q_dot[-1])
    # the observation: link 2 in contact, its position along the link, no mode yet
    assert obs[16:20].tolist() == [0, 1, 1, 1] and 0 < obs[22] <= 1
    assert obs[24 + 3 * 2 : 27 + 3 * 2].tolist() == [1, 0, 0]


def test_masks_at_the_touch_are_the_feasible_modes_of_the_new_contact_set(touched):
    env, *_ = touched
    plan = env.segments[-1].plan
    q, q_dot, q_ddot, theta = plan.q[-1], plan.q_dot[-1], plan.q_ddot[-1], plan.theta[-1]
    mask = env.action_masks()
    expected = set()
    for i in range(N_MODES):
        if not is_canonical(i, (1, 2, 3)):
            assert not mask[i]
            continue
        mode = decode_mode(i, (1, 2, 3))
        thd, _ = inelastic_touch(env.task, mode, q, q_dot, theta, plan.theta_dot[-1])
        report = check_feasibility(env.task, q, theta, mode, q_dot, thd, q_ddot, forces=True)
        if report.feasible and switch_refusal("-R-S", mode, plan.slip_velocity[-1]) is None:
            expected.add(i)
    assert set(np.flatnonzero(mask)) == expected
    assert {str(decode_mode(i, (1, 2, 3))) for i in expected} == {"-RSS", "-SSS"}


@pytest.mark.parametrize(("mode", "cost"), [("-SSS", 147.37), ("-RSS", 128.19)])
def test_the_episode_finishes_with_a_chosen_three_contact_mode(mode, cost):
    env = _model(event_rule="decide")
    env.reset(seed=0)
    env.step(_act(env, "-R-R", 1.0))
    env.step(_act(env, "-R-S"))
    t_touch = env.t
    # the fraction chooses nothing: the continuation ends at the polynomial's end, t_goal
    _, r, term, _, info = env.step((mode_index(mode), np.array([0.0])))
    assert term and info["is_success"], info["failure"]
    assert info["mode"] == mode and env.decisions == 3
    assert info["episode_cost"] == pytest.approx(cost, abs=0.01)
    cont = env.segments[-1].plan
    assert cont.t[0] == t_touch and cont.start_jumps[0] > 0  # the inelastic touch
    assert cont.polynomials[0].t_a == 1.0 and cont.polynomials[0].t_b == 2.0
    assert np.array_equal(cont.q[0], env.segments[-2].plan.q[-1])
    again = _model(event_rule="decide")
    again.reset(seed=0)
    again.step(_act(again, "-R-R", 1.0))
    again.step(_act(again, "-R-S"))
    assert again.step((mode_index(mode), np.array([1.0])))[1] == r
    if mode == "-RSS":  # the join rule's choice: the join rule's episode
        join = _model()
        join.reset(seed=0)
        join.step(_act(join, "-R-R", 1.0))
        info_join = join.step(_act(join, "-R-S"))[4]
        assert info_join["contact_events"] == ("t=1.750 link 2 joined S -> -RSS",)
        assert info["episode_cost"] == pytest.approx(info_join["episode_cost"], rel=1e-4)
        assert np.abs(join.theta - env.theta).max() < 1e-9


def test_a_masked_out_mode_at_the_touch_fails_with_its_condition():
    env = _model(event_rule="decide")
    env.reset(seed=0)
    env.step(_act(env, "-R-R", 1.0))
    env.step(_act(env, "-R-S"))
    _, _, term, _, info = env.step(_act(env, "-SRS"))
    assert term and info["failure_code"] == FailureCode.EQ24_RANK_JA
    assert "eq. 24" in info["failure"] and "t=1.750" in info["failure"]


@pytest.mark.parametrize(("max_decisions", "decisions", "touch"), [(2, 2, False), (3, 3, True)])
def test_the_decision_cap_keeps_the_join_rule_when_no_decision_is_left(
    max_decisions, decisions, touch
):
    env = _model(event_rule="decide", max_decisions=max_decisions)
    env.reset(seed=0)
    env.step(_act(env, "-R-R", 1.0))
    _, _, term, _, info = env.step(_act(env, "-R-S"))
    assert bool(info["touch"]) == touch and term == (not touch)
    if touch:
        _, _, term, _, info = env.step(_act(env, "-RSS"))
    assert term and info["is_success"] and env.decisions == decisions


def test_a_decided_episode_in_pybullet():
    env = gym.make("WholeArmGrasp-v0", event_rule="decide").unwrapped
    env.reset(seed=0)
    env.step(_act(env, "-R-R", 1.0))
    _, _, term, _, info = env.step(_act(env, "-R-S"))
    assert not term and info["touch"] and env.t == pytest.approx(1.75, abs=1e-6)
    _, _, term, _, info = env.step(_act(env, "-SSS"))
    assert term and info["is_success"], info["failure"]
    assert info["pose_error_mm"] < 5.0
    assert abs(info["cost"] - info["planned_cost"]) <= 0.10 * info["planned_cost"]


# --- 2. redundancy -------------------------------------------------------------------------


def test_null_motion_sign_moves_the_sliding_contact_through_the_env():
    """-R-R to 1.5 s, then -R-S with null_motion -0.3 / 0 / +0.3 (docs/modeling.md section 5:
    8.8 mm toward the joint, -1.4 mm, 5.8 mm toward the tip within 0.2 s)."""
    ds, costs = {}, {}
    for c in (-0.3, 0.0, 0.3):
        env = _model(redundancy=True)
        env.reset(seed=0)
        env.step(_act(env, "-R-R", 1.5, 0.0))
        _, _, term, _, info = env.step(_act(env, "-R-S", None, c))
        assert term and info["is_success"] and info["null_motion"] == c, info["failure"]
        plan = env.segments[-1].plan
        assert plan.t[0] == 1.5 and plan.null_motions == [c]
        ds[c] = plan.contact_position[200, 3] - plan.contact_position[0, 3]
        costs[c] = info["episode_cost"]
    assert ds[0.3] > 5e-3 and ds[-0.3] < -8e-3 and ds[-0.3] < ds[0.0] < ds[0.3]
    plain = _model()
    plain.reset(seed=0)
    plain.step(_act(plain, "-R-R", 1.5))
    assert plain.step(_act(plain, "-R-S"))[4]["episode_cost"] == costs[0.0]


# --- 3. switching on the move --------------------------------------------------------------


def test_switching_on_the_move_keeps_the_nominal_velocity():
    env = _model(switch_on_move=True)
    env.reset(seed=0)
    env.step(_act(env, "-R-R", 1.5))
    first = env.segments[-1].plan
    v = (np.asarray(env.task.q_goal) - np.asarray(env.task.q_start)) / env.task.t_goal
    assert np.allclose(first.q_dot[-1], v, atol=1e-12) and np.allclose(first.q_dot[0], 0)
    _, _, term, _, info = env.step(_act(env, "-R-S"))  # R->S in motion
    assert term and info["is_success"], info["failure"]
    second = env.segments[-1].plan
    assert np.allclose(second.q_dot[0], v, atol=1e-12) and np.allclose(second.q_dot[-1], 0)
    rest = _model()
    rest.reset(seed=0)
    rest.step(_act(rest, "-R-R", 1.5))
    assert rest.step(_act(rest, "-R-S"))[4]["episode_cost"] != info["episode_cost"]


def test_sliding_to_rolling_while_slipping_is_masked_and_refused():
    env = _model(switch_on_move=True)
    env.reset(seed=0)
    env.step(_act(env, "-R-R", 1.0))
    env.step(_act(env, "-R-S", 1.4))
    assert env.t == pytest.approx(1.4) and abs(env._end_slip[3]) > 1e-2
    mask = env.action_masks()
    assert not mask[mode_index("-R-R")] and mask[mode_index("-R-S")]
    # the masks are the moving state's checks and the switch rule, mode by mode
    q, q_dot, _ = env._object_state()
    assert np.allclose(q_dot, env.segments[-1].plan.q_dot[-1], atol=1e-12)
    for i in np.flatnonzero([is_canonical(i, (1, 3)) for i in range(N_MODES)]):
        mode = decode_mode(int(i), (1, 3))
        ok = (
            check_feasibility(
                env.task, q, env.theta, mode, q_dot, env.theta_dot, np.zeros(3), forces=True
            ).feasible
            and switch_refusal("-R-S", mode, env._end_slip) is None
        )
        assert mask[i] == ok, str(mode)
    _, _, term, _, info = env.step(_act(env, "-R-R"))
    assert term and info["failure_code"] == FailureCode.SWITCH_REFUSED == 114
    assert "S->R on link 3" in info["failure"] and "slip" in info["failure"]


# --- spaces, checkers, determinism, errors -------------------------------------------------

DEXTEROUS = (
    "WholeArmGraspDexterous-v0",
    "WholeArmGraspDexterousBox-v0",
    "WholeArmGraspDexterousDiscrete-v0",
)


@pytest.mark.parametrize("kwargs", [{"redundancy": True}, {"event_rule": "decide"}])
def test_checkers_on_the_new_spaces(kwargs):
    from stable_baselines3.common.env_checker import check_env as sb3_check

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(_model(**kwargs, switch_on_move=True), skip_render_check=True)
        for wrap in (BoxActions, DiscreteActions):
            sb3_check(wrap(_model(**kwargs)), warn=True)
    param = ParameterizedActions(_model(**kwargs))
    param.action_space.seed(0)
    param.reset(seed=0)
    for _ in range(5):
        obs, _, term, _, _ = param.step(param.action_space.sample())
        assert param.observation_space.contains(obs)
        if term:
            param.reset()


@pytest.mark.parametrize("env_id", DEXTEROUS[1:])
def test_sb3_checker_on_the_dexterous_encodings(env_id):
    from stable_baselines3.common.env_checker import check_env as sb3_check

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id, physics="model")
        sb3_check(env, warn=True)
    size = {"WholeArmGraspDexterousBox-v0": (18,), "WholeArmGraspDexterousDiscrete-v0": ()}
    assert env.action_space.shape == size[env_id]
    if "Discrete" in env_id:
        assert env.action_space.n == 240
    base = env.unwrapped
    assert base.event_rule == "decide" and base.redundancy and not base.switch_on_move
    assert base.task_family == "dexterous"


@pytest.mark.parametrize("env_id", DEXTEROUS)
def test_dexterous_ids_are_deterministic_under_a_seed(env_id):
    def episode():
        env = gym.make(env_id, physics="model")
        env.action_space.seed(7)
        obs, _ = env.reset(seed=11)
        trace = [obs.tobytes()]
        for _ in range(6):
            obs, r, term, _, info = env.step(env.action_space.sample())
            trace.append((obs.tobytes(), r, info["failure"], info["touch"]))
            if term:
                obs, _ = env.reset()
                trace.append(obs.tobytes())
        return trace

    assert episode() == episode()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"event_rule": "stop"}, "event_rule must be 'join' or 'decide'"),
        ({"event_rule": None}, "event_rule"),
        ({"redundancy": "yes"}, "redundancy must be True or False"),
        ({"switch_on_move": 1}, "switch_on_move must be True or False"),
    ],
)
def test_bad_new_arguments_raise_clear_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        _model(**kwargs)


@pytest.mark.parametrize(
    ("null_levels", "match"),
    [
        ((2.0,), "null_levels must be distinct numbers in"),
        ((0.0, 0.0), "distinct"),
        ((), "at least one"),
        (("a",), "null_levels"),
        ((-0.5, 0.0, 0.5), "needs redundancy=True"),
    ],
)
def test_bad_null_levels_raise_clear_errors(null_levels, match):
    with pytest.raises(ValueError, match=match):
        gym.make("WholeArmGraspDiscrete-v0", physics="model", null_levels=null_levels)


def test_bad_null_motion_actions_raise_clear_errors():
    env = _model(redundancy=True)
    env.reset(seed=0)
    for params in ([0.5, 1.5], [0.5, np.nan], [0.5, 0.0, 0.0]):
        with pytest.raises(ValueError, match=r"invalid action .* null_motion in \[-1, 1\]"):
            env.step((mode_index("-R-R"), np.array(params)))
    plain = _model()
    plain.reset(seed=0)
    with pytest.raises(ValueError, match="invalid action"):
        plain.step((mode_index("-R-R"), np.array([0.5, 0.0])))
    box = BoxActions(_model(redundancy=True))
    box.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(18,\)"):
        box.step(np.zeros(17, np.float32))
    # the state is untouched: a valid action still works
    assert env.step((mode_index("-R-R"), np.array([1.0, 0.0])))[4]["is_success"]


def test_the_harness_records_the_mode_a_continuation_requests():
    """After a stopping touch the requested mode names the new contact set (-RSS, not -R-S)."""
    from wag_gym.envs.whole_arm_grasp import WholeArmGraspEnv
    from wag_gym.evaluation.harness import evaluate
    from wag_gym.evaluation.policy import native_action

    class Plan:
        name = "plan"

        def reset(self, env):
            self.steps = iter([("-R-R", 1.0), ("-R-S", 2.0), ("-RSS", 2.0)])

        def act(self, obs, env):
            return native_action(env, *next(self.steps))

    env = WholeArmGraspEnv(physics="model", event_rule="decide")
    (record,) = evaluate(Plan(), env, [None])
    assert record.success and record.modes == ["-R-R", "-R-S", "-RSS"]
    assert record.end_modes == ["-R-R", "-R-S", "-RSS"]
