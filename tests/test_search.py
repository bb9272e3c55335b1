"""The search over the environment's decisions (baselines.search) and the env's planning interface
it stands on (snapshot / restore / planning_copy / mode_refusal, the ``grasp`` reset option)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import wag_gym  # noqa: F401  (registers the ids)
from baselines.policies import exhaustive_search
from baselines.search import decision_planner, decision_search, redundant
from wag_gym.envs.whole_arm_grasp import WholeArmGraspEnv
from wag_gym.failures import FailureCode
from wag_gym.grasp import admissible_grasps
from wag_gym.modes import ContactMode, decode_mode, is_canonical, mode_index


def _model(**kwargs) -> WholeArmGraspEnv:
    env = WholeArmGraspEnv(physics="model", **kwargs)
    env.reset(seed=0)
    return env


def _act(env, mode, t_next=None, null=None):
    u = 1.0 if t_next is None else env.fraction_for(t_next)
    return mode_index(mode), np.array([u] if null is None else [u, null])


def _touched():
    """-R-R to 1 s, then -R-S under the stop rule: finger 2's first link touches at 1.75 s."""
    env = _model(event_rule="decide")
    env.step(_act(env, "-R-R", 1.0))
    env.step(_act(env, "-R-S"))
    assert env.continuing and env.contacts == (1, 2, 3)
    return env


# ------------------------------------------------------------------ the env's planning interface
def test_restore_replays_a_step_bit_for_bit():
    env = _touched()
    state = env.snapshot()
    first = env.step(_act(env, "-RSS"))
    after = (env.t, env.episode_cost, env.theta.copy(), len(env.segments))
    env.restore(state)
    assert env.continuing and env.t == pytest.approx(1.75, abs=1e-6) and len(env.segments) == 2
    env.step(_act(env, "-SSS"))  # another branch, then back again
    env.restore(state)
    again = env.step(_act(env, "-RSS"))
    assert first[0].tobytes() == again[0].tobytes() and first[1] == again[1]
    assert first[4]["is_success"] and again[4]["is_success"]
    assert (env.t, env.episode_cost, len(env.segments)) == (after[0], after[1], after[3])
    assert np.array_equal(env.theta, after[2])


def test_snapshot_refuses_pybullet_and_planning_copy_leaves_the_original_alone():
    env = WholeArmGraspEnv()  # PyBullet
    env.reset(seed=0)
    with pytest.raises(RuntimeError, match="physics='model'"):
        env.snapshot()
    env.step(_act(env, "-R-R", 1.0))
    twin = env.planning_copy()
    assert twin.physics == "model" and twin.t == env.t and twin.snapshot()["t"] == env.t
    twin.step(_act(twin, "-R-R"))
    assert twin.t == env.task.t_goal and env.t == pytest.approx(1.0) and len(env.segments) == 1
    _, _, term, _, info = env.step(_act(env, "-R-R"))  # the original continues in PyBullet
    assert term and info["is_success"] and info["physics"] == "pybullet"
    env.close()
    with pytest.raises(RuntimeError, match="reset env"):
        WholeArmGraspEnv(physics="model").planning_copy()
    with pytest.raises(ValueError, match="snapshot"):
        _model().restore({"t": 0.0})


def test_mode_refusal_names_the_condition_and_agrees_with_the_masks():
    env = _model()
    mask = env.action_masks()
    for index in range(16):
        if is_canonical(index, env.contacts):
            why, code = env.mode_refusal(decode_mode(index, env.contacts))
            assert (why == "") == bool(mask[index]) and (code == 0) == (why == "")
    why, code = env.mode_refusal("-S-S")  # at rest at t = 0: the force problem refuses it
    assert "infeasible at t=0.000" in why and code != FailureCode.NONE


def test_failure_time_and_link_are_in_info():
    env = _model(max_decisions=4)
    for u in (0.2, 0.25, 0.5):
        env.step((mode_index("-R-R"), np.array([u], np.float32)))
    _, _, term, _, info = env.step((mode_index("-S-R"), np.array([1.0], np.float32)))
    assert term and info["failure_code"] != 0
    assert env.t - 1e-9 <= info["failure_time"] <= env.task.t_goal
    assert info["failure_link"] in (-1, 0, 1, 2, 3)


def test_the_grasp_reset_option_starts_from_that_grasp():
    env = _model()
    task = env.task
    cand = admissible_grasps(task)[5]
    env.reset(options={"task": task, "grasp": cand})
    assert np.array_equal(env.theta, cand.theta) and env.grasp is cand
    with pytest.raises(ValueError, match="needs options\\['task'\\]"):
        env.reset(options={"grasp": cand})
    with pytest.raises(ValueError, match="Grasp or GraspCandidate"):
        env.reset(options={"task": task, "grasp": cand.theta})
    assert np.array_equal(env.theta, cand.theta)  # bad options changed nothing


# ------------------------------------------------------------------ decision_search
def test_on_todays_env_it_is_the_exhaustive_search():
    env = _model()
    ref = exhaustive_search(env.task, env.grasp.theta, grid=0.5, torque_limit=env.torque_limit)
    res = decision_search(env, grid=0.5)
    assert res.found and ref.found and res.complete
    assert res.modes == ref.modes and res.n_evaluations == ref.n_evaluations
    assert res.switch_times == pytest.approx(ref.switch_times, abs=1e-6)
    assert res.cost == pytest.approx(ref.cost, rel=1e-7)  # float32 fractions: ~1e-7 s apart


def test_its_plan_replays_on_the_env_to_its_cost():
    env = _model(event_rule="decide", redundancy=True)
    res = decision_search(env, grid=0.5, null_levels=(-1.0, 0.0, 1.0))
    assert res.found and len(res.actions) == len(res.modes) == len(res.null_motions)
    env.reset(seed=0)
    for action in res.actions:
        _, _, term, _, info = env.step(action)
    assert term and info["is_success"] and env.episode_cost == res.cost


def test_it_branches_over_every_mode_at_a_touch():
    env = _touched()
    res = decision_search(env, grid=0.25)
    # two modes pass the masks at the touch (-RSS, -SSS); the continuation has one end time
    assert res.found and res.modes == ["-RSS"] and res.n_evaluations == 2 and res.touches == 0
    assert res.cost == pytest.approx(128.19, abs=0.01) and res.starts == [env.t]
    assert env.continuing and len(env.segments) == 2  # the search ran on a copy


def test_null_level_zero_is_the_search_without_redundancy():
    plain = decision_search(_model(), grid=0.5)
    red = decision_search(_model(redundancy=True), grid=0.5, null_levels=(0.0,))
    assert (red.modes, red.cost) == (plain.modes, plain.cost)
    assert red.n_evaluations == plain.n_evaluations
    assert redundant(ContactMode("-R-S")) and redundant(ContactMode("-SSS"))
    assert not redundant(ContactMode("-R-R")) and not redundant(ContactMode("SRSR"))


def test_the_budget_and_first_found_stop_it():
    env = _model()
    first = decision_search(env, grid=0.5, first_found=True)
    assert first.found and first.complete
    cut = decision_search(env, grid=0.5, max_evaluations=3)
    assert cut.n_evaluations == 3 and not cut.complete


def test_improve_bounds_the_branch_and_bound_after_its_first_plan():
    env = _model()
    first = decision_search(env, grid=0.5, first_found=True)
    best = decision_search(env, grid=0.5)
    assert best.n_evaluations > first.n_evaluations + 10 and best.cost < first.cost
    zero = decision_search(env, grid=0.5, improve=0)
    assert (zero.modes, zero.cost, zero.n_evaluations) == (
        first.modes,
        first.cost,
        first.n_evaluations,
    )
    some = decision_search(env, grid=0.5, improve=10)
    assert some.n_evaluations == first.n_evaluations + 10 and not some.complete
    assert best.cost <= some.cost < first.cost
    roomy = decision_search(env, grid=0.5, improve=10_000)
    assert (roomy.modes, roomy.cost, roomy.n_evaluations) == (
        best.modes,
        best.cost,
        best.n_evaluations,
    )
    capped = decision_search(env, grid=0.5, improve=10_000, max_evaluations=5)
    assert capped.n_evaluations == 5


def test_on_children_reports_every_solved_child_once_from_its_own_state():
    """The hook sees each expanded state once, back at that state, with the children solved
    there: as many as the search counts, the failures those the observer hears of, and the
    plan the same as without the hook."""
    env = _model()
    plain = decision_search(env, grid=0.5, max_evaluations=150)
    seen, reported, failed = [], [], []

    def at_state(twin):
        seen.append((twin.t, twin.observe().copy()))

    def children(twin, evaluated):
        reported.append((twin.t, twin.observe().copy(), evaluated))

    hooked = decision_search(
        env,
        grid=0.5,
        max_evaluations=150,
        on_state=at_state,
        on_children=children,
        observer=lambda *a: failed.append(a),
    )
    assert (hooked.modes, hooked.cost, hooked.n_evaluations) == (
        plain.modes,
        plain.cost,
        plain.n_evaluations,
    )
    assert sum(len(e) for _, _, e in reported) == hooked.n_evaluations
    assert sum(bool(i["failure_code"]) for _, _, e in reported for _, i in e) == len(failed) > 0
    assert len(reported) == len(seen)  # every expanded state solved a child here
    states = {(t, o.tobytes()) for t, o in seen}
    assert all((t, o.tobytes()) in states for t, o, _ in reported)


def test_the_discrepancy_order_unbounded_is_the_depth_first_optimum():
    """Limited discrepancy search walks the same tree: with no budget it ends complete at the
    same cost, and its plan replays on the env to that cost."""
    env = _model()
    depth = decision_search(env, grid=0.5)
    lds = decision_search(env, grid=0.5, order="discrepancy")
    assert lds.found and lds.complete and lds.cost == pytest.approx(depth.cost, rel=1e-12)
    env.reset(seed=0)
    for action in lds.actions:
        _, _, term, _, info = env.step(action)
    assert term and info["is_success"] and env.episode_cost == lds.cost


def test_the_discrepancy_order_solves_each_child_once_and_rejects_a_plan_once():
    """With a verify that rejects every plan nothing bounds either walk: both solve the whole
    tree, so the passes that revisit it solve no child twice and verify no plan twice."""
    env = _model()
    depth = decision_search(env, grid=0.5, verify=lambda actions: False)
    lds = decision_search(env, grid=0.5, verify=lambda actions: False, order="discrepancy")
    assert not depth.found and not lds.found and lds.complete
    assert lds.n_evaluations == depth.n_evaluations == 44
    assert lds.n_rejected == depth.n_rejected == 14


def _grid_ranking(twin) -> list:
    """Every admitted mode in mask order, each to t_goal, then (where it is a segment's length
    away) to the middle of the time left."""
    out = []
    for i in np.flatnonzero(twin.action_masks()):
        mode = decode_mode(int(i), twin.contacts)
        out.append(_act(twin, mode))
        t_mid = twin.t + 0.5 * (twin.task.t_goal - twin.t)
        if not twin.continuing and t_mid >= twin.t + twin.min_segment:
            out.append(_act(twin, mode, t_mid))
    return out


@pytest.mark.parametrize("order", ["depth", "discrepancy"])
def test_a_root_ranking_chooses_the_first_decisions_and_the_ranking_the_rest(order):
    """``root_ranking`` gives the start state's children only: with none the search solves
    nothing; with one action every plan starts with it, and the search below it is the
    ranking's search from the state that action leads to, at the same cost."""
    env = _model()
    nothing = decision_search(env, ranking=_grid_ranking, root_ranking=lambda twin: [], order=order)
    assert not nothing.found and nothing.n_evaluations == 0 and nothing.complete
    second = _grid_ranking(env)[1]  # -R-R to the middle of the episode, not the ranking's first
    assert env.fraction_for(env.task.t_goal / 2) == pytest.approx(float(second[1][0]))
    plan = decision_search(
        env, ranking=_grid_ranking, root_ranking=lambda twin: [second], order=order
    )
    assert plan.found and plan.modes[0] == "-R-R" and plan.starts[1] == pytest.approx(1.0)
    assert int(plan.actions[0][0]) == int(second[0])
    np.testing.assert_array_equal(plan.actions[0][1], second[1])
    after = env.planning_copy()
    after.step(second)
    below = decision_search(after, ranking=_grid_ranking, order=order)
    assert plan.cost == below.cost and plan.n_evaluations == below.n_evaluations + 1
    assert plan.modes[1:] == below.modes
    unranked = decision_search(env, ranking=_grid_ranking, order=order)
    assert unranked.found and unranked.n_evaluations > plan.n_evaluations  # more first choices
    with pytest.raises(ValueError, match="root_ranking replaces ranking's first decision: it n"):
        decision_search(env, root_ranking=_grid_ranking)


@pytest.mark.parametrize("order", ["depth", "discrepancy"])
def test_an_incumbent_is_acted_out_first_within_the_budget(order):
    """The zero-decision incumbent (four equal all-rolling segments) on the default task: with
    ``first_found`` it is the plan, in its 4 segments; with a budget of 2 it is cut and nothing
    is found; unbounded the search returns the optimum over the grid, as without it, or the
    incumbent where the grid has nothing cheaper (ties keep it)."""
    from baselines.policies import FixedPolicy

    env = _model()
    first = decision_search(env, grid=0.5, first_found=True, incumbent=FixedPolicy(4), order=order)
    fixed = FixedPolicy(4)
    fixed.reset(env)
    replay = env.planning_copy()
    for _ in range(4):
        _, _, terminated, _, info = replay.step(fixed.act(replay.observe(), replay))
    assert terminated and info["is_success"]
    assert first.found and first.n_evaluations == 4 and first.cost == replay.episode_cost
    assert first.modes == ["-R-R"] * 4 and first.starts == pytest.approx([0.0, 0.5, 1.0, 1.5])
    cut = decision_search(env, grid=0.5, max_evaluations=2, incumbent=FixedPolicy(4), order=order)
    assert not cut.found and cut.n_evaluations == 2 and not cut.complete
    best = decision_search(env, grid=0.5, order=order)
    seeded = decision_search(env, grid=0.5, incumbent=FixedPolicy(4), order=order)
    assert seeded.found and seeded.complete
    assert seeded.cost == min(best.cost, first.cost)


def test_the_discrepancy_orders_first_pass_is_the_first_child_all_the_way_down():
    """Pass 0 follows the first child of every state: the first plan found is the all-rolling
    plan of the canonical order's first children (one segment to t_goal), in one solve; with a
    budget the hook hears every solved child once."""
    env = _model()
    first = decision_search(env, grid=0.5, first_found=True, order="discrepancy")
    assert first.found and first.n_evaluations == 1 and first.modes == ["-R-R"]
    reported = []
    cut = decision_search(
        env, grid=0.5, max_evaluations=20, order="discrepancy",
        on_children=lambda twin, evaluated: reported.extend(evaluated),
    )  # fmt: skip
    assert cut.n_evaluations == len(reported) == 20 and not cut.complete


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"grid": 0.3}, "must divide t_goal"),
        ({"grid": -1.0}, "grid must be a finite time"),
        ({"null_levels": (2.0,)}, "null_levels must be numbers in \\[-1, 1\\], got \\[2.0\\]"),
        ({"null_levels": ()}, "null_levels"),
        ({"max_evaluations": 0}, "max_evaluations must be a positive integer, got 0"),
        ({"improve": -1}, "improve must be an integer >= 0 or None, got -1"),
        ({"improve": 2.5}, "improve must be an integer >= 0 or None, got 2.5"),
        ({"order": "breadth"}, "order must be one of \\('depth', 'discrepancy'\\), got 'breadth'"),
    ],
)
def test_bad_arguments_raise_clear_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        decision_search(_model(), **kwargs)


def test_it_searches_a_wrapped_env_from_its_state():
    env = gym.make("WholeArmGraspDiscrete-v0", physics="model")
    env.reset(seed=0)
    res = decision_search(env, grid=1.0)
    assert res.found and res.starts[0] == 0.0
    env.close()


# ------------------------------------------------------------------ join-rule plans in a decide env
def test_answer_touch_replays_the_join_rule_in_a_decide_env():
    from baselines.policies import answer_touch

    join = _model()
    join.step(_act(join, "-R-R", 1.0))
    _, _, term, _, info = join.step(_act(join, "-R-S"))
    assert term and info["is_success"] and join.segments[-1].plan.events  # link 2 joined
    env = _touched()
    assert str(env.join_mode) == "-RSS" and _model().join_mode is None
    _, _, term, _, info = env.step(answer_touch(env))
    assert term and info["is_success"] and env.decisions == 3
    # the same motion; the touch instant's torque enters the stopped segment's Simpson sum
    # before the touch (the join rule's after it): 4e-5 apart
    assert env.episode_cost == pytest.approx(join.episode_cost, rel=1e-4)


def test_fraction_for_the_final_segment_after_a_late_touch():
    env = _touched()
    env.t = env.task.t_goal - 0.5 * env.min_segment  # a touch closer to t_goal than min_segment
    assert env.fraction_for(env.task.t_goal) == 1.0
    with pytest.raises(ValueError, match="must be >= t \\+ min_segment"):
        env.fraction_for(env.task.t_goal - 0.01)


# ------------------------------------------------------------------ decision_planner
def test_the_planner_is_a_function_of_its_seed_and_its_plan_replays():
    env = _model(event_rule="decide", redundancy=True)
    a = decision_planner(env, it_max=2, seed=4, null_levels=(-1.0, 0.0, 1.0))
    b = decision_planner(env, it_max=2, seed=4, null_levels=(-1.0, 0.0, 1.0))
    assert a.found and (a.modes, a.starts, a.cost) == (b.modes, b.starts, b.cost)
    assert [x[1].tobytes() for x in a.actions] == [x[1].tobytes() for x in b.actions]
    env.reset(seed=0)
    for action in a.actions:
        _, _, term, _, info = env.step(action)
    assert term and info["is_success"] and env.episode_cost == a.cost
    env.reset(seed=0)
    more = decision_planner(env, it_max=6, seed=4, null_levels=(-1.0, 0.0, 1.0))
    assert more.cost <= a.cost  # later generations only add subgoals (same first draws)
    best = decision_search(_model(event_rule="decide", redundancy=True), grid=0.25,
                           null_levels=(-1.0, 0.0, 1.0), max_evaluations=3000)  # fmt: skip
    assert best.cost <= more.cost * 1.02  # the grid optimum is about as good


def test_the_planner_branches_at_a_touch():
    env = _touched()
    res = decision_planner(env, it_max=1, seed=0)
    assert res.found and res.modes == ["-RSS"] and res.n_evaluations == 2


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"it_max": 0}, "it_max must be an integer >= 1, got 0"),
        ({"retries": -1}, "retries must be an integer >= 0"),
        ({"max_frontier": 0}, "max_frontier must be an integer >= 1 or None, got 0"),
        ({"null_levels": ("a",)}, "null_levels must be numbers"),
    ],
)
def test_the_planner_rejects_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        decision_planner(_model(redundancy=True), **kwargs)


def test_search_over_an_encodings_fractions_replays_in_that_encoding():
    """``fractions``: the optimum over the Discrete encoding's own actions (5 time bins)."""
    from wag_gym.envs import DiscreteActions
    from wag_gym.envs.encodings import encode_discrete

    bins = (1.0, 0.75, 0.5, 0.25, 0.0)
    env = _model()
    plan = decision_search(env, fractions=bins, max_evaluations=400)
    assert plan.found
    assert all(float(params[0]) in bins for _, params in plan.actions)
    grid = decision_search(_model(), max_evaluations=400)  # on the 0.25 s grid instead
    assert grid.found and grid.cost != plan.cost
    enc = DiscreteActions(WholeArmGraspEnv(physics="model"), bins=5)
    enc.reset(seed=0)
    for index, params in plan.actions:
        _, _, terminated, _, info = enc.step(encode_discrete(index, float(params[0]), 5))
    assert terminated and info["is_success"]
    assert enc.unwrapped.episode_cost == pytest.approx(plan.cost, rel=1e-12)
    with pytest.raises(ValueError, match="fractions"):
        decision_search(_model(), fractions=[1.5])


def test_the_exhaustive_policy_over_an_encodings_fractions_is_the_encodings_bound():
    """``ExhaustivePolicy(fractions=...)`` replays the search over the encoding's actions: its
    plan is the one ``decision_search`` finds with those fractions, not the grid's, and it
    replays to the goal at the planned cost; bad fractions are refused by value."""
    from baselines.policies import ExhaustivePolicy

    bins = (1.0, 0.75, 0.5, 0.25, 0.0)
    policy = ExhaustivePolicy(fractions=list(bins), max_evaluations=400)
    env = _model()
    policy.reset(env)
    want = decision_search(_model(), fractions=bins, max_evaluations=400)
    assert policy.result.actions and policy.planned_cost == want.cost
    assert [(i, list(p)) for i, p in policy.result.actions] == [
        (i, list(p)) for i, p in want.actions
    ]
    obs, done = None, False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.act(obs, env))
        done = terminated or truncated
    assert info["is_success"] and env.episode_cost == pytest.approx(want.cost, rel=1e-12)
    for bad in ([], [1.5], (0.5, True), "0.5"):
        with pytest.raises(ValueError, match=r"fractions must be None or a non-empty sequence"):
            ExhaustivePolicy(fractions=bad)


# ------------------------------------------------------------ rehearsal (simulator in the loop)
def _same_actions(a, b) -> bool:
    return len(a) == len(b) and all(
        int(x[0]) == int(y[0]) and np.array_equal(x[1], y[1]) for x, y in zip(a, b, strict=True)
    )


def test_verify_keeps_the_cheapest_plan_it_accepts():
    plain = decision_search(_model(), grid=0.5)
    everything = decision_search(_model(), grid=0.5, verify=lambda actions: True)
    assert _same_actions(everything.actions, plain.actions) and everything.cost == plain.cost
    assert everything.n_rejected == 0 and plain.n_rejected == 0
    # reject the optimum alone: the next cheapest plan wins, one rejection
    second = decision_search(
        _model(), grid=0.5, verify=lambda actions: not _same_actions(actions, plain.actions)
    )
    assert second.found and second.n_rejected == 1 and second.cost >= plain.cost
    assert not _same_actions(second.actions, plain.actions)
    nothing = decision_search(_model(), grid=0.5, verify=lambda actions: False)
    assert not nothing.found and nothing.complete and nothing.n_rejected >= 2


def test_a_rehearsal_runs_the_plan_in_a_nominal_pybullet_world():
    import math

    from baselines.search import Rehearsal

    env = WholeArmGraspEnv(mismatch=True)  # PyBullet with a drawn plant
    env.reset(seed=3)
    twin = env.rehearsal_copy()
    assert twin.physics == "pybullet" and twin.plant is None and env.plant is not None
    twin.close()
    one = [_act(env, "-R-R")]  # the paper's task in one rolling segment: PyBullet executes it
    assert Rehearsal(env)(one)
    # a goal tolerance below PyBullet's ~1 mm tracking error: the model reaches the goal, the
    # rehearsal (which has the env's arguments) does not
    tight = _model(goal_tolerance=(1e-4, math.radians(0.01)))
    assert tight.step(one[0])[4]["is_success"]
    tight.reset(seed=0)
    rehearsal = Rehearsal(tight)
    assert not rehearsal(one) and (rehearsal.n_rehearsals, rehearsal.n_passed) == (1, 0)
    rehearsal.close()
    assert env.t == 0.0 and env.decisions == 0 and tight.t == 0.0  # the envs are untouched
    env.close()
    with pytest.raises(RuntimeError, match="reset env"):
        WholeArmGraspEnv(physics="model").rehearsal_copy()


def test_the_rehearsed_exhaustive_policy_replays_only_what_pybullet_executes():
    import math

    from baselines.policies import ExhaustivePolicy

    tight = _model(goal_tolerance=(1e-4, math.radians(0.01)))
    policy = ExhaustivePolicy(grid=0.5, max_evaluations=12, rehearse=True)
    policy.reset(tight)
    assert not policy.result.found and policy.n_rehearsals == policy.result.n_rejected >= 1
    with pytest.raises(ValueError, match="rehearse must be True or False, got 'yes'"):
        ExhaustivePolicy(rehearse="yes")


@pytest.mark.parametrize("bins", [2, 3, 5, 9])
def test_bin_fractions_are_the_encodings_own_switching_fractions(bins):
    """``bin_fractions(K)``: every fraction the discrete encoding decodes, each once, largest
    first, and each encodes back to its bin."""
    from wag_gym.envs.encodings import bin_fractions, decode_discrete, encode_discrete

    fractions = bin_fractions(bins)
    decoded = [decode_discrete(j, bins)[1] for j in range(bins)]
    assert fractions == sorted(decoded, reverse=True) and len(set(fractions)) == bins
    assert fractions[0] == 1.0 and fractions[-1] == 0.0
    assert [encode_discrete(0, f, bins) for f in fractions] == list(range(bins - 1, -1, -1))


@pytest.mark.parametrize("bins", [1, 0, 2.0, True, "5"])
def test_bin_fractions_rejects_a_bad_bin_count(bins):
    from wag_gym.envs.encodings import bin_fractions

    with pytest.raises(ValueError, match="bins must be an integer >= 2"):
        bin_fractions(bins)
