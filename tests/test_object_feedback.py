"""Object-pose feedback in the PyBullet executor (``ExecutionSettings.object_gain``) and the joint
motion it rests on (``joint_motion_for_object_motion``)."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import wag_gym  # noqa: F401  (registers the ids)
from wag_gym.envs.whole_arm_grasp import WholeArmGraspEnv
from wag_gym.mechanics.contact import CF_GAP, N_FIELDS, contact_kinematics
from wag_gym.mechanics.instant import joint_motion_for_object_motion
from wag_gym.modes import ContactMode
from wag_gym.sim.executor import ContactFeedbackState, ExecutionSettings, execute_plan
from wag_gym.task import TaskParams

RESULTS = Path(__file__).resolve().parents[1] / "results"
OBJECT_MOTION = np.array([0.004, -0.003, 0.02])  # an object displacement: 4 mm, -3 mm, 1.1 deg


def _records(p, q, theta) -> np.ndarray:
    C = np.zeros((4, N_FIELDS))
    for k in range(4):
        contact_kinematics(p, q, np.zeros(3), theta, np.zeros(4), k, C[k])
    return C


@pytest.fixture(scope="module")
def grasp():
    env = WholeArmGraspEnv(physics="model")
    env.reset(seed=0)
    task = env.task
    return task, task.packed(), np.asarray(task.q_start, float), env.grasp.theta.copy()


@pytest.mark.parametrize("mode", ["-R-R", "-R-S", "-S-S", "RRRR", "SRSR"])
def test_the_joint_motion_is_the_pseudo_inverse_solution(grasp, mode):
    """Against numpy's pseudo-inverse of J_A applied to G_A^T dq: the minimum-norm solution for
    up to four rows, least squares beyond (the whole-arm modes)."""
    from wag_gym.mechanics.assembly import constraint_rows

    _, p, q, theta = grasp
    codes = ContactMode(mode).codes
    C = _records(p, q, theta)
    dtheta, ok = joint_motion_for_object_motion(codes, C, OBJECT_MOTION)
    GA, JA, *_ = constraint_rows(codes, C)
    want = np.linalg.pinv(JA) @ (GA.T @ OBJECT_MOTION)
    assert ok and np.allclose(dtheta, want, rtol=1e-9, atol=1e-12)
    if JA.shape[0] <= 4:  # the rows hold exactly
        assert np.allclose(JA @ dtheta, GA.T @ OBJECT_MOTION, atol=1e-12)


@pytest.mark.parametrize("rows", [2, 3, 4, 5, 6])
def test_the_damped_joint_motion_minimises_the_damped_residual(rows):
    """With damping lambda, dtheta is the minimiser of |J dtheta - b|^2 + lambda^2 |dtheta|^2 (its
    gradient J^T (J dtheta - b) + lambda^2 dtheta vanishes) for up to four rows and beyond, and
    lambda = 0 is the exact (pseudo-inverse) solution."""
    from wag_gym.mechanics.instant import _joint_motion_of_rows

    rng = np.random.default_rng(rows)
    J = 0.08 * rng.standard_normal((rows, 4))
    b = 1e-3 * rng.standard_normal(rows)
    lam = 0.02
    dtheta, ok = _joint_motion_of_rows(J, b, lam)
    assert ok
    gradient = J.T @ (J @ dtheta - b) + lam**2 * dtheta
    assert np.linalg.norm(gradient) < 1e-12 * max(np.linalg.norm(J.T @ b), 1e-30) + 1e-15
    exact, _ = _joint_motion_of_rows(J, b, 0.0)
    assert np.allclose(exact, np.linalg.pinv(J) @ b, rtol=1e-9, atol=1e-12)
    assert not np.allclose(dtheta, exact, rtol=1e-3)  # the damping acts


def test_the_damping_bounds_the_joint_motion_near_a_singular_configuration():
    """Rows with a singular value of 1e-6 m/rad: the exact joint motion along it is 1e6 times the
    row error, the damped one at most |b| / (2 lambda), and along the well-conditioned
    directions the damped solution stays within lambda^2 / sigma^2 of the exact one."""
    from wag_gym.mechanics.instant import _joint_motion_of_rows

    U, _ = np.linalg.qr(np.random.default_rng(1).standard_normal((4, 4)))
    V, _ = np.linalg.qr(np.random.default_rng(2).standard_normal((4, 4)))
    sigma = np.array([0.1, 0.08, 0.06, 1e-6])
    J = U @ np.diag(sigma) @ V.T
    lam = 0.01
    weak = U[:, 3] * 1e-3  # a 1 mm row error along the vanishing direction
    exact, ok = _joint_motion_of_rows(J, weak, 0.0)
    assert ok and np.linalg.norm(exact) > 100.0
    damped, _ = _joint_motion_of_rows(J, weak, lam)
    assert np.linalg.norm(damped) <= 1e-3 / (2 * lam)
    strong = U[:, 0] * 1e-3
    exact, _ = _joint_motion_of_rows(J, strong, 0.0)
    damped, _ = _joint_motion_of_rows(J, strong, lam)
    assert np.linalg.norm(damped - exact) <= (lam / sigma[0]) ** 2 * np.linalg.norm(exact) * 1.01


def test_the_joint_motion_keeps_the_contact_gaps_to_first_order(grasp):
    """Finite differences at the paper's grasp (-R-R): moving the object by eps dq alone opens
    the distal contacts' gaps by O(eps); moving the joints by eps dtheta too leaves O(eps^2)."""
    _, p, q, theta = grasp
    codes = ContactMode("-R-R").codes
    C0 = _records(p, q, theta)
    dtheta, ok = joint_motion_for_object_motion(codes, C0, OBJECT_MOTION)
    assert ok
    for eps in (1e-2, 1e-3):
        moved = _records(p, q + eps * OBJECT_MOTION, theta)
        carried = _records(p, q + eps * OBJECT_MOTION, theta + eps * dtheta)
        for k in (1, 3):
            alone = abs(moved[k, CF_GAP] - C0[k, CF_GAP])
            with_joints = abs(carried[k, CF_GAP] - C0[k, CF_GAP])
            assert alone > 0.1 * eps * np.linalg.norm(OBJECT_MOTION[:2])
            assert with_joints < 20 * eps**2 * np.linalg.norm(OBJECT_MOTION) + 1e-12


def test_without_contacts_there_is_no_joint_motion():
    C = np.zeros((4, N_FIELDS))
    dtheta, ok = joint_motion_for_object_motion(ContactMode("----").codes, C, OBJECT_MOTION)
    assert not ok and not dtheta.any()


def _executed(task, plan, theta, settings):
    from wag_gym.sim.scene import GraspScene

    with GraspScene(task) as scene:
        scene.reset(task.q_start, theta)
        return execute_plan(scene, plan, settings)


def test_a_zero_gain_is_todays_execution_bit_for_bit():
    from wag_gym.mechanics.inverse import solve_segment

    task = TaskParams()
    env = WholeArmGraspEnv(physics="model")
    env.reset(seed=0)
    plan = solve_segment(task, ContactMode("-R-R"), 0.0, 0.5, env.grasp.theta)
    a, b = (
        _executed(task, plan, env.grasp.theta, s)
        for s in (None, ExecutionSettings(object_gain=0.0))
    )
    for name in ("q", "q_dot", "theta", "theta_dot", "tau"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.cost == b.cost


def test_the_feedback_executes_a_plan_the_joint_tracking_misses():
    """Tier task 0 (train split): the shipped agent's 200-segment lookahead finds a plan in the
    model that the joint tracking alone ends 1.25 deg off the goal angle (beyond the 1 deg
    tolerance); with the object feedback PyBullet ends within it, at the same decisions
    (``results/object_feedback_gain``)."""
    from agents import PRETRAINED_DIR
    from baselines.policies import GuidedPolicy
    from wag_gym.evaluation.harness import evaluate
    from wag_gym.evaluation.sb3 import load_agent

    agent = load_agent(PRETRAINED_DIR / "WholeArmGraspDexterousDiscrete-v0")
    guided = GuidedPolicy(agent, max_evaluations=200)
    env_id = "WholeArmGraspDexterous-v0"
    (tracked,) = evaluate(guided, env_id, [0], physics="pybullet")
    fed = {"execution_settings": {"object_gain": 3.0}}
    (fedback,) = evaluate(guided, env_id, [0], physics="pybullet", env_kwargs=fed)
    assert not tracked.success and tracked.goal_error_deg > 1.1
    assert fedback.success and fedback.goal_error_deg < 0.7
    assert (fedback.modes, fedback.switch_times) == (tracked.modes, tracked.switch_times)
    assert fedback.cost == pytest.approx(tracked.cost, rel=0.05)  # the same effort, near enough


def test_the_integral_action_is_the_pi_law_on_the_pose_error(grasp):
    """``_object_feedback`` with ``g_I > 0``: after n steps of one constant pose error e (zero
    velocity error) the offsets are ``dtheta((g + g_I n dt) e)`` and ``dtheta(g_I e)``, the
    segment's integral ``E = n dt e``; at ``g_I = 0`` they are the proportional ``g dtheta(e)``
    and zero, and E stays zero."""
    from wag_gym.sim.executor import _object_feedback

    task, p, q, theta = grasp
    codes = ContactMode("-R-R").codes
    C = _records(p, q, theta)
    plain, _ = joint_motion_for_object_motion(codes, C, OBJECT_MOTION)
    object_states = [(v, 0.0) for v in q]
    joint_states = [(v, 0.0) for v in theta]
    g, g_i, dt, n = 4.0, 10.0, task.dt, 7
    for gain_i in (0.0, g_i):
        integral, records = np.zeros(3), np.zeros((4, N_FIELDS))
        for _ in range(n):
            offset, rate = _object_feedback(
                p, codes, object_states, joint_states, q + OBJECT_MOTION, np.zeros(3), g, gain_i,
                dt, integral, records, 0.0,
            )  # fmt: skip
        assert np.allclose(integral, n * dt * OBJECT_MOTION * (gain_i > 0), rtol=1e-12, atol=0)
        assert np.allclose(offset, (g + gain_i * n * dt) * plain, rtol=1e-9, atol=1e-15)
        assert np.allclose(rate, gain_i * plain, rtol=1e-9, atol=1e-15)


def test_the_gap_closure_closes_each_gap_by_its_amount_to_first_order(grasp):
    """Finite differences at the paper's grasp (-R-R), the object held: moving the joints by
    eps dtheta with ``J_A dtheta = b`` (``b`` a closure of link 1's gap on its normal row) closes
    link 1's gap by eps times the closure and leaves link 3's to O(eps^2)."""
    from wag_gym.mechanics.instant import joint_motion_for_gap_closure

    _, p, q, theta = grasp
    codes = ContactMode("-R-R").codes
    C0 = _records(p, q, theta)
    closure = np.array([0.0, 1e-3, 0.0, 0.0])
    dtheta, ok = joint_motion_for_gap_closure(codes, C0, closure)
    assert ok and np.linalg.norm(dtheta) > 0
    for eps in (1e-1, 1e-2):
        moved = _records(p, q, theta + eps * dtheta)
        closed = C0[1, CF_GAP] - moved[1, CF_GAP]
        assert closed == pytest.approx(eps * closure[1], rel=20 * eps)
        assert abs(moved[3, CF_GAP] - C0[3, CF_GAP]) < 50 * eps**2 * np.linalg.norm(dtheta) ** 2
    # the closures of links outside the mode are ignored
    outside = joint_motion_for_gap_closure(codes, C0, closure + np.array([5e-3, 0, 5e-3, 0]))[0]
    assert np.array_equal(outside, dtheta)


def test_the_contact_feedback_integrates_only_the_separation_of_the_modes_links(grasp):
    """``_contact_feedback`` with a measured distance d on link 1 (separated), -0.2 mm on link 3
    (touching) and a free link 0 with a stale S: after n steps S = (0, n dt d, 0, 0), the offsets
    add ``dtheta_c(g_c S)`` and ``dtheta_c(g_c (0, d, 0, 0))`` to the ones given, and a link
    farther than ``contact_search`` counts as that far."""
    from wag_gym.mechanics.instant import joint_motion_for_gap_closure
    from wag_gym.sim.executor import _contact_feedback

    task, p, q, theta = grasp
    codes = ContactMode("-R-R").codes
    C = _records(p, q, theta)
    distances = {1: 1.5e-3, 3: -2e-4}

    def closest(bodyA, bodyB, distance, linkIndexA):  # PyBullet's signature; [8] the distance
        d = distances.get(linkIndexA)
        return [] if d is None or d > distance else [(0,) * 8 + (d,)]

    g_c, dt, n = 20.0, task.dt, 5
    for search in (5e-3, 1e-3):  # the second puts link 1 beyond the search distance
        settings = ExecutionSettings(object_gain=4.0, contact_gain=g_c, contact_search=search)
        state = ContactFeedbackState(separation=np.array([7.0, 0.0, 0.0, 0.0]))
        separation = state.separation
        given = [0.1, 0.2, 0.3, 0.4]
        for _ in range(n):
            offset, rate = _contact_feedback(
                closest, 0, 1, codes, settings, dt, state, C, given, given
            )
        d = min(distances[1], search)
        assert np.allclose(separation, [0.0, n * dt * d, 0.0, 0.0], rtol=1e-12, atol=0)
        want = joint_motion_for_gap_closure(codes, C, g_c * separation)[0]
        want_rate = joint_motion_for_gap_closure(codes, C, np.array([0.0, g_c * d, 0.0, 0.0]))[0]
        assert np.allclose(np.subtract(offset, given), want, rtol=1e-12, atol=1e-15)
        assert np.allclose(np.subtract(rate, given), want_rate, rtol=1e-12, atol=1e-15)


def test_the_squeeze_relief_integrates_the_touching_links_force_excess(grasp):
    """With ``force_gain`` g_f: link 1 touching with 2 N over the plan (two contact points),
    link 3 separated (no contact point: no excess, its gap is the contact feedback's) and a free
    link 0 with a stale F: after n steps F = (0, 2 n dt, 0, 0) and the offsets add
    ``dtheta_c(g_c S - g_f F)`` and ``dtheta_c(g_c d - g_f (0, 2, 0, 0))``."""
    from wag_gym.mechanics.instant import joint_motion_for_gap_closure
    from wag_gym.sim.executor import _contact_feedback

    task, p, q, theta = grasp
    codes = ContactMode("-R-R").codes
    C = _records(p, q, theta)
    distances = {1: -1e-5, 3: 1e-3}

    def closest(bodyA, bodyB, distance, linkIndexA):
        d = distances.get(linkIndexA)
        return [] if d is None or d > distance else [(0,) * 8 + (d,)]

    def contacts(bodyA, bodyB):  # PyBullet's contact points: [3] the link, [9] the normal force
        return [(0, 0, 0, 1) + (0,) * 5 + (f,) for f in (7.0, 5.0)]

    f_plan = [0.0, 10.0, 0.0, 4.0]
    g_c, g_f, dt, n = 20.0, 3e-3, task.dt, 5
    settings = ExecutionSettings(object_gain=4.0, contact_gain=g_c, force_gain=g_f)
    state = ContactFeedbackState(squeeze=np.array([3.0, 0.0, 0.0, 0.0]))
    separation, squeeze = state.separation, state.squeeze
    given = [0.1, 0.2, 0.3, 0.4]
    for _ in range(n):
        offset, rate = _contact_feedback(
            closest, 0, 1, codes, settings, dt, state, C, given, given, contacts, f_plan
        )
    assert np.allclose(squeeze, [0.0, 2.0 * n * dt, 0.0, 0.0], rtol=1e-12, atol=0)
    assert np.allclose(separation, [0.0, 0.0, 0.0, n * dt * 1e-3], rtol=1e-12, atol=0)
    closure = g_c * separation - g_f * squeeze
    closure_rate = g_c * np.array([0.0, 0.0, 0.0, 1e-3]) - g_f * np.array([0.0, 2.0, 0.0, 0.0])
    want = joint_motion_for_gap_closure(codes, C, closure)[0]
    want_rate = joint_motion_for_gap_closure(codes, C, closure_rate)[0]
    assert np.allclose(np.subtract(offset, given), want, rtol=1e-12, atol=1e-15)
    assert np.allclose(np.subtract(rate, given), want_rate, rtol=1e-12, atol=1e-15)
    # released, the relief adds nothing and F stays as it is: the contact feedback alone
    state.released, before = True, squeeze.copy()
    offset, rate = _contact_feedback(
        closest, 0, 1, codes, settings, dt, state, C, given, given, contacts, f_plan
    )
    want = joint_motion_for_gap_closure(codes, C, g_c * separation)[0]
    assert np.array_equal(squeeze, before)
    assert np.allclose(np.subtract(offset, given), want, rtol=1e-12, atol=1e-15)


def test_the_squeeze_relief_brings_the_open_loops_forces_and_cost_to_the_plan():
    """Fixed-4 on the paper's task in PyBullet, open loop: the last segment's links press harder
    than the plan's normal forces and the executed cost exceeds the planned one; the relief
    (g_f = 3e-3) brings both closer to the plan (a relief of the wrong sign would press harder)."""
    from baselines.policies import make_policy

    settings = {"object_gain": 4.0, "object_integral_gain": 20.0, "contact_gain": 50.0}
    excess, overrun = [], []
    for force_gain in (0.0, 3e-3):
        env = WholeArmGraspEnv(execution_settings={**settings, "force_gain": force_gain})
        obs, _ = env.reset(seed=0)
        scene = env._physics.scene_at(None, None)
        policy = make_policy("fixed", n_segments=4)
        policy.reset(env)
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy.act(obs, env))
            done = terminated or truncated
        assert info["is_success"]
        f_n = np.zeros(4)
        for cp in scene.client.getContactPoints(bodyA=scene.hand_id, bodyB=scene.object_id):
            f_n[cp[3]] += cp[9]
        last = env.segments[-1].plan
        excess.append(np.sum(f_n) - np.sum(last.f_n[-1]))
        overrun.append(env.episode_cost / sum(seg.plan.cost for seg in env.segments) - 1.0)
        env.close()
    assert excess[0] > 0.2 and overrun[0] > 0.04  # N over the plan; cost over 4 % above it
    assert abs(excess[1]) < 0.5 * excess[0] and 0 < overrun[1] < 0.75 * overrun[0]


def test_the_squeeze_relief_is_released_only_beyond_its_limits():
    """Fixed-4 on the paper's task, open loop: the object stays within 1 mm / 0.5 deg of the plan,
    so with those limits the relief is never released and the episode executes bit for bit as
    without limits; with a 1 um limit it is released in the first segment and F stays zero."""
    from baselines.policies import make_policy

    relief = {"object_gain": 4.0, "object_integral_gain": 20.0, "contact_gain": 50.0}
    relief["force_gain"] = 3e-3
    runs = {}
    for name, limits in (
        ("none", {}),
        ("wide", {"relief_position_limit": 1e-3, "relief_angle_limit": np.radians(0.5)}),
        ("tight", {"relief_position_limit": 1e-6}),
    ):
        env = WholeArmGraspEnv(execution_settings={**relief, **limits})
        obs, _ = env.reset(seed=0)
        policy = make_policy("fixed", n_segments=4)
        policy.reset(env)
        done, released = False, []
        while not done:
            obs, _, terminated, truncated, info = env.step(policy.act(obs, env))
            released.append(env._physics._feedback_state.released)
            done = terminated or truncated
        runs[name] = (np.concatenate([seg.execution.tau for seg in env.segments]), released)
        squeeze = env._physics._feedback_state.squeeze.copy()
        env.close()
    assert runs["wide"][1] == [False] * 4 and np.array_equal(runs["wide"][0], runs["none"][0])
    assert runs["tight"][1] == [True] * 4 and np.array_equal(squeeze, np.zeros(4))
    assert not np.array_equal(runs["tight"][0], runs["none"][0])


def test_the_contact_feedback_keeps_a_thinner_links_contact():
    """Tier task 7 (train split) under a plant whose links are 2 mm thinner than the model's:
    planner-1's plan loses link 0's contact in PyBullet with the object feedback alone, and
    reaches the goal with the contact feedback added, from the same plan."""
    from baselines.policies import make_policy
    from wag_gym.envs.mismatch import PlantDraw
    from wag_gym.evaluation.harness import evaluate

    thin = PlantDraw(1.0, 1.0, 1.0, -0.002, (0.0, 0.0, 0.0, 0.0), 0.0, 0.0, 0)
    outcomes = []
    for contact_gain in (0.0, 20.0):
        settings = {"object_gain": 4.0, "contact_gain": contact_gain}
        kwargs = {"execution_settings": settings, "mismatch": thin, "feedback": "open"}
        (record,) = evaluate(
            make_policy("planner", it_max=1, seed=0),
            "WholeArmGraspDexterousMismatch-v0",
            [7],
            physics="pybullet",
            env_kwargs=kwargs,
        )
        outcomes.append(record)
    alone, fed = outcomes
    assert not alone.success and "lost contact on link 0" in alone.failure
    assert fed.success  # the same plan: the failed episode's decisions are its first ones
    assert fed.modes[: len(alone.modes)] == alone.modes


def test_the_last_only_integral_acts_in_the_segment_that_ends_at_the_goal():
    """``object_integral_last_only``: a segment that ends before ``t_goal`` executes exactly as
    the proportional feedback, one that ends at ``t_goal`` exactly as the integral in every
    segment; in a plan of several segments the integral starts at the last segment's first
    instant."""
    from wag_gym.mechanics.inverse import concatenate_results, solve_segment
    from wag_gym.sim.executor import _integral_start

    task = TaskParams()
    env = WholeArmGraspEnv(physics="model")
    env.reset(seed=0)
    theta = env.grasp.theta
    proportional = ExecutionSettings(object_gain=4.0)
    everywhere = ExecutionSettings(object_gain=4.0, object_integral_gain=20.0)
    last_only = ExecutionSettings(
        object_gain=4.0, object_integral_gain=20.0, object_integral_last_only=True
    )
    first = solve_segment(task, ContactMode("-R-R"), 0.0, 0.5, theta)
    whole = solve_segment(task, ContactMode("-R-R"), 0.0, task.t_goal, theta)
    assert first.feasible and whole.feasible
    for plan, same_as, other in (
        (first, proportional, everywhere),
        (whole, everywhere, proportional),
    ):
        got, want, not_want = (_executed(task, plan, theta, s) for s in (last_only, same_as, other))
        for name in ("q", "theta", "tau"):
            assert np.array_equal(getattr(got, name), getattr(want, name)), name
        assert not np.array_equal(got.tau, not_want.tau)  # the two settings differ on it
    second = solve_segment(
        task,
        ContactMode("-R-R"),
        0.5,
        task.t_goal,
        first.theta[-1],
        first.theta_dot[-1],
        segment_index=1,
    )
    plan = concatenate_results([first, second])
    start = _integral_start(plan, last_only, task.t_goal)
    assert plan.t[start] == pytest.approx(0.5) and plan.segment[start] == plan.segment[-1]
    assert np.all(plan.segment[:start] != plan.segment[-1])
    assert _integral_start(plan, everywhere, task.t_goal) == 0
    assert _integral_start(first, last_only, task.t_goal) == len(first.t)


def test_the_rehearsal_world_executes_with_the_envs_settings():
    env = WholeArmGraspEnv(execution_settings={"object_gain": 2.0})
    env.reset(seed=0)
    twin = env.rehearsal_copy()
    assert twin._physics.settings == ExecutionSettings(object_gain=2.0)
    twin.close()
    env.close()


@pytest.mark.parametrize(
    "bad, message",
    [
        ({"object_gain": -1.0}, r"object_gain must be a finite number >= 0, got -1.0"),
        ({"object_gain": float("inf")}, r"object_gain must be a finite number >= 0, got inf"),
        ({"object_gain": True}, r"object_gain must be a finite number >= 0, got True"),
        ({"object_integral_gain": -2.0}, r"object_integral_gain must be a finite number >= 0"),
        (
            {"object_integral_gain": 2.0},
            r"object_integral_gain=2.0 needs object_gain > 0 .*, got object_gain=0.0",
        ),
        (
            {"object_gain": 4.0, "object_integral_last_only": True},
            r"object_integral_last_only=True needs object_integral_gain > 0 .*, got "
            r"object_integral_gain=0",
        ),
        (
            {"object_gain": 4.0, "object_integral_gain": 2.0, "object_integral_last_only": 1},
            r"object_integral_last_only must be True or False, got 1",
        ),
        (
            {"contact_gain": 20.0},
            r"contact_gain=20.0 needs object_gain > 0 .*, got object_gain=0.0",
        ),
        ({"contact_gain": -1.0}, r"contact_gain must be a finite number >= 0, got -1.0"),
        ({"contact_search": 0.0}, r"contact_search must be a finite number > 0, got 0.0"),
        (
            {"object_gain": 4.0, "force_gain": 1e-3},
            r"force_gain=0.001 needs contact_gain > 0 .*, got contact_gain=0.0",
        ),
        ({"force_gain": -1e-3}, r"force_gain must be a finite number >= 0, got -0.001"),
        (
            {"object_gain": 4.0, "contact_gain": 50.0, "relief_angle_limit": 0.01},
            r"relief_angle_limit=0.01 needs force_gain > 0 .*, got force_gain=0",
        ),
        (
            {
                "object_gain": 4.0,
                "contact_gain": 50.0,
                "force_gain": 1e-3,
                "relief_position_limit": 0,
            },
            r"relief_position_limit must be a finite number > 0, got 0",
        ),
        (
            {"feedback_damping": 0.01},
            r"feedback_damping=0.01 needs object_gain > 0 .*, got object_gain=0.0",
        ),
        (
            {"object_gain": 4.0, "feedback_damping": -0.01},
            r"feedback_damping must be a finite number >= 0, got -0.01",
        ),
        (
            {"object_gain": 4.0, "feedback_damping": float("nan")},
            r"feedback_damping must be a finite number >= 0, got nan",
        ),
        ({"kp": "150"}, r"kp must be a finite number >= 0, got '150'"),
        ({"slip_threshold": 0.0}, r"slip_threshold must be a finite number > 0, got 0.0"),
        ({"contact_every": 2.5}, r"contact_every must be an integer >= 1, got 2.5"),
        ({"gain": 3.0}, r"unknown fields \['gain'\]; expected some of \['kp'"),
        (3.0, r"must be None, an ExecutionSettings or a mapping of its fields, got 3.0"),
    ],
)
def test_bad_execution_settings_raise_clear_errors(bad, message):
    with pytest.raises(ValueError, match=message):
        gym.make("WholeArmGraspDexterous-v0", physics="model", execution_settings=bad)


def test_the_contact_feedback_configs_run_the_gain_the_train_split_picks():
    """The held-out contact-feedback config runs the g_c that the train-split study picks (the
    smallest with the most successes over its policies, results/contact_gain_mismatch), on top
    of the chosen g and g_I, and the study sees only the train split under the held-out draws'
    convention."""
    from experiments import CONFIG_DIR
    from experiments.benchmark import load_benchmark_config
    from experiments.closed_loop import load_closed_loop_config

    study = load_benchmark_config(CONFIG_DIR / "contact_gain_mismatch.yaml")
    summary = json.loads((RESULTS / "contact_gain_mismatch" / "summary.json").read_text())
    successes: dict[float, int] = {}
    for entry in study["policies"]:
        setting = ExecutionSettings.of(entry["env_kwargs"]["execution_settings"])
        assert (setting.object_gain, setting.object_integral_gain) == (4.0, 20.0)
        (train,) = [v for k, v in summary["policies"][entry["name"]].items() if k != "default"]
        successes[setting.contact_gain] = (
            successes.get(setting.contact_gain, 0) + train["n_success"]
        )
    assert set(successes) == {10.0, 20.0, 50.0, 100.0}
    picked = min(g for g, n in successes.items() if n == max(successes.values()))
    chosen = load_closed_loop_config(CONFIG_DIR / "closed_loop_contact.yaml")
    held_out = chosen["sections"]["mismatch"]
    for entry in held_out["policies"]:
        setting = ExecutionSettings.of(
            {**held_out["env_kwargs"], **entry["env_kwargs"]}.get("execution_settings")
        )
        assert (setting.object_gain, setting.object_integral_gain, setting.contact_gain) == (
            4.0, 20.0, picked
        )  # fmt: skip
    assert not set(study["task_seeds"]) & set(held_out["task_seeds"])
    assert (study["env"], study["env_seeds"], study["env_seed_stride"]) == (
        held_out["env"], held_out["env_seeds"], held_out["env_seed_stride"]
    )  # fmt: skip


def test_the_feedback_configs_give_every_run_valid_settings():
    """The committed feedback configs load, and every entry's execution settings are valid with
    the gain the train-split study picks."""
    from experiments import CONFIG_DIR
    from experiments.benchmark import load_benchmark_config
    from experiments.closed_loop import load_closed_loop_config

    sections = [load_benchmark_config(CONFIG_DIR / "dexterous_feedback.yaml")]
    closed_loop = load_closed_loop_config(CONFIG_DIR / "closed_loop_feedback.yaml")
    sections += closed_loop["sections"].values()
    gains = set()
    for cfg in sections:
        for entry in cfg["policies"]:
            settings = {**cfg["env_kwargs"], **entry["env_kwargs"]}.get("execution_settings")
            gains.add(ExecutionSettings.of(settings).object_gain)
    assert gains == {0.0, 4.0}  # the nominal section's reference rows run without it
    study = load_benchmark_config(CONFIG_DIR / "object_feedback_gain.yaml")
    assert {ExecutionSettings.of(e["env_kwargs"].get("execution_settings")).object_gain
            for e in study["policies"]} == {0.0, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0}  # fmt: skip
    # the study under mismatch chooses on the train split only, the held-out draws' convention
    under = load_benchmark_config(CONFIG_DIR / "object_feedback_gain_mismatch.yaml")
    assert {ExecutionSettings.of(e["env_kwargs"].get("execution_settings")).object_gain
            for e in under["policies"]} == {4.0, 6.0, 8.0}  # fmt: skip
    held_out = closed_loop["sections"]["mismatch"]
    integral = load_benchmark_config(CONFIG_DIR / "object_integral_gain_mismatch.yaml")
    last = load_benchmark_config(CONFIG_DIR / "object_integral_last_mismatch.yaml")
    settings = [
        ExecutionSettings.of(e["env_kwargs"]["execution_settings"]) for e in integral["policies"]
    ]
    last_settings = [
        ExecutionSettings.of(e["env_kwargs"]["execution_settings"]) for e in last["policies"]
    ]
    assert {s.object_gain for s in settings + last_settings} == {4.0}
    assert {s.object_integral_gain for s in settings} == {0.0, 2.0, 5.0, 10.0, 20.0, 40.0}
    assert {(s.object_integral_gain, s.object_integral_last_only) for s in last_settings} == {
        (10.0, True), (20.0, True), (40.0, True)
    }  # fmt: skip
    # the held-out config runs the setting the train-split studies pick: the most successes over
    # their policies, ties to the smaller g_I, then to the integral in every segment
    # (results/object_integral_gain_mismatch and results/object_integral_last_mismatch)
    successes: dict[tuple[float, bool], int] = {}
    for name, study, study_settings in (
        ("object_integral_gain_mismatch", integral, settings),
        ("object_integral_last_mismatch", last, last_settings),
    ):
        summary = json.loads((RESULTS / name / "summary.json").read_text())
        for entry, setting in zip(study["policies"], study_settings, strict=True):
            (train,) = [v for k, v in summary["policies"][entry["name"]].items() if k != "default"]
            key = (setting.object_integral_gain, setting.object_integral_last_only)
            successes[key] = successes.get(key, 0) + train["n_success"]
    picked, last_only = min(k for k, n in successes.items() if n == max(successes.values()))
    assert not last_only
    chosen = load_closed_loop_config(CONFIG_DIR / "closed_loop_integral.yaml")
    for sec in chosen["sections"].values():
        for entry in sec["policies"]:
            setting = ExecutionSettings.of(
                {**sec["env_kwargs"], **entry["env_kwargs"]}.get("execution_settings")
            )
            assert setting.object_integral_gain in (0.0, picked) and setting.object_gain == 4.0
    assert (
        picked
        == ExecutionSettings.of(
            chosen["sections"]["mismatch"]["env_kwargs"]["execution_settings"]
        ).object_integral_gain
    )
    for study in (under, integral, last):
        assert not set(study["task_seeds"]) & set(held_out["task_seeds"])
        assert (study["env"], study["env_seeds"], study["env_seed_stride"]) == (
            held_out["env"],
            held_out["env_seeds"],
            held_out["env_seed_stride"],
        )


def test_the_gap_closure_of_a_closure_and_its_rate_is_two_closures_bit_for_bit(grasp):
    """``gap_closure_motion`` (the executor's one compiled call per step) gives exactly what
    ``joint_motion_for_gap_closure`` gives for each of its two closures."""
    from wag_gym.mechanics.instant import gap_closure_motion, joint_motion_for_gap_closure

    _, p, q, theta = grasp
    codes = ContactMode("-R-R").codes
    C = _records(p, q, theta)
    closure, rate = np.array([3e-3, 1e-3, 0.0, 2e-4]), np.array([0.0, -4e-2, 0.0, 1e-2])
    both = gap_closure_motion(codes, C, closure, rate)
    for got, b in zip(both, (closure, rate)):
        assert np.array_equal(got, joint_motion_for_gap_closure(codes, C, b)[0])


def test_the_squeeze_relief_configs_differ_from_their_comparisons_by_the_relief_alone():
    """The squeeze relief's two configs run the contact-feedback executor of the configs they
    are compared with, the force gain added: segment_costs_force.yaml is segment_costs.yaml with
    g_f = 3e-3, and force_gain_mismatch.yaml's g_f = 0 policies are contact_gain_mismatch.yaml's
    g_c = 50 ones, and relief_release_mismatch.yaml's are the g_f = 3e-3 ones with the release's
    limits."""
    import dataclasses

    import yaml

    from experiments import CONFIG_DIR
    from experiments.benchmark import load_benchmark_config

    base = yaml.safe_load((CONFIG_DIR / "segment_costs.yaml").read_text())
    force = yaml.safe_load((CONFIG_DIR / "segment_costs_force.yaml").read_text())
    assert force.pop("execution_settings") == {**base.pop("execution_settings"), "force_gain": 3e-3}
    assert force == base

    def settings_of(path, suffix):
        policies = load_benchmark_config(CONFIG_DIR / path)["policies"]
        return {
            p["name"].removesuffix(suffix): ExecutionSettings.of(
                p["env_kwargs"]["execution_settings"]
            )
            for p in policies
            if p["name"].endswith(suffix)
        }

    without = settings_of("force_gain_mismatch.yaml", " gf=0.0")
    assert without and without == settings_of("contact_gain_mismatch.yaml", " gc=50")
    relieved = settings_of("force_gain_mismatch.yaml", " gf=0.003")
    assert {n: s.force_gain for n, s in relieved.items()} == dict.fromkeys(without, 3e-3)
    released = settings_of("relief_release_mismatch.yaml", " released")
    limits = {"relief_position_limit": 1e-3, "relief_angle_limit": 0.00873}
    assert released == {n: dataclasses.replace(s, **limits) for n, s in relieved.items()}


def test_the_released_relief_closed_loop_runs_the_train_splits_executor():
    """closed_loop_relief.yaml runs relief_release_mismatch.yaml's executor in every section,
    and that executor is closed_loop_contact.yaml's with the released relief added."""
    import dataclasses

    from experiments import CONFIG_DIR
    from experiments.benchmark import load_benchmark_config
    from experiments.closed_loop import load_closed_loop_config

    study = load_benchmark_config(CONFIG_DIR / "relief_release_mismatch.yaml")
    (train,) = {
        ExecutionSettings.of(p["env_kwargs"]["execution_settings"]) for p in study["policies"]
    }
    relief = load_closed_loop_config(CONFIG_DIR / "closed_loop_relief.yaml")
    contact = load_closed_loop_config(CONFIG_DIR / "closed_loop_contact.yaml")
    for section in relief["sections"].values():
        assert ExecutionSettings.of(section["env_kwargs"]["execution_settings"]) == train
    base = ExecutionSettings.of(contact["sections"]["mismatch"]["env_kwargs"]["execution_settings"])
    assert train == dataclasses.replace(
        base, force_gain=3e-3, relief_position_limit=1e-3, relief_angle_limit=0.00873
    )


def test_the_damped_closed_loop_runs_the_damping_the_train_split_picks():
    """closed_loop_damped.yaml runs closed_loop_relief.yaml's executor with the feedback_damping
    that feedback_damping_mismatch.yaml picks on the train split (the smallest with the most
    successes over its policies, results/feedback_damping_mismatch), in every section, and that
    study is relief_release_mismatch.yaml's with the damping alone added."""
    import dataclasses

    from experiments import CONFIG_DIR
    from experiments.benchmark import load_benchmark_config
    from experiments.closed_loop import load_closed_loop_config

    released = load_benchmark_config(CONFIG_DIR / "relief_release_mismatch.yaml")
    (base,) = {
        ExecutionSettings.of(p["env_kwargs"]["execution_settings"]) for p in released["policies"]
    }
    study = load_benchmark_config(CONFIG_DIR / "feedback_damping_mismatch.yaml")
    summary = json.loads((RESULTS / "feedback_damping_mismatch" / "summary.json").read_text())
    successes: dict[float, int] = {}
    for entry in study["policies"]:
        setting = ExecutionSettings.of(entry["env_kwargs"]["execution_settings"])
        assert setting == dataclasses.replace(base, feedback_damping=setting.feedback_damping)
        (train,) = [v for k, v in summary["policies"][entry["name"]].items() if k != "default"]
        successes[setting.feedback_damping] = (
            successes.get(setting.feedback_damping, 0) + train["n_success"]
        )
    assert set(successes) == {0.005, 0.01, 0.02}
    picked = min(lam for lam, n in successes.items() if n == max(successes.values()))
    damped = load_closed_loop_config(CONFIG_DIR / "closed_loop_damped.yaml")
    relief = load_closed_loop_config(CONFIG_DIR / "closed_loop_relief.yaml")
    for name, section in damped["sections"].items():
        settings = ExecutionSettings.of(section["env_kwargs"]["execution_settings"])
        assert settings == dataclasses.replace(base, feedback_damping=picked)
        assert section["task_seeds"] == relief["sections"][name]["task_seeds"]
    assert not set(study["task_seeds"]) & set(damped["sections"]["mismatch"]["task_seeds"])


def test_the_budget_study_varies_only_the_agents_search_of_the_damped_closed_loop():
    """closed_loop_budget.yaml runs closed_loop_damped.yaml's env, executor, draws, re-planner,
    teacher and agent runs; its agents differ from the damped study's only in their search's
    budget, beam and bound, every search budget is distinct within a beam, and its figure's draw
    is one of its episodes (task 26's first mismatch seed)."""
    from experiments import CONFIG_DIR
    from experiments.benchmark import GUIDED_OPTIONS
    from experiments.closed_loop import load_closed_loop_config

    damped = load_closed_loop_config(CONFIG_DIR / "closed_loop_damped.yaml")["sections"]["mismatch"]
    budget = load_closed_loop_config(CONFIG_DIR / "closed_loop_budget.yaml")
    section = budget["sections"]["mismatch"]
    for key in ("env", "physics", "env_kwargs", "task_seeds", "env_seeds", "env_seed_stride"):
        assert section[key] == damped[key], key
    by_name = {e["name"]: e for e in damped["policies"]}
    assert section["reference"] == "receding-10-fallback"
    for entry in section["policies"]:
        if entry["kind"] != "agent":
            assert entry == by_name[entry["name"]]
    agents = [e for e in section["policies"] if e["kind"] == "agent"]
    damped_agents = [e for e in damped["policies"] if e["kind"] == "agent"]
    (runs,) = {tuple(e["params"]["run"]) for e in agents + damped_agents}
    assert len(runs) == 3
    searches = set()
    for entry in agents:
        params = {k: v for k, v in entry["params"].items() if k != "run"}
        assert set(params) <= {"lookahead", *GUIDED_OPTIONS}
        key = (params["top_k"], params.get("first_found", True), params.get("improve"))
        assert (key, params["lookahead"]) not in searches
        searches.add((key, params["lookahead"]))
    assert {s[0][0] for s in searches} == {2, 3, 5}
    assert budget["targets"] == {"cost_ratio": 1.05, "times_faster": 100.0, "success": 0.9}
    fig = budget["figure"]
    assert fig["env"] == section["env"] and fig["task_seed"] in section["task_seeds"]
    assert fig["env_seed"] == section["env_seed_stride"] * (fig["task_seed"] + 1) + min(
        section["env_seeds"]
    )
    for key in ("open", "closed"):
        settings = fig[key]["env_kwargs"]["execution_settings"]
        assert settings == section["env_kwargs"]["execution_settings"]


@pytest.mark.parametrize(
    "name",
    ["closed_loop_discrepancy.yaml", "closed_loop_small_budget.yaml", "closed_loop_fallback.yaml"],
)
def test_the_discrepancy_studies_are_the_budget_study_with_their_agents_search(name):
    """closed_loop_discrepancy.yaml, closed_loop_small_budget.yaml and closed_loop_fallback.yaml
    are closed_loop_budget.yaml (their base) but for their agents: the base's entries again
    where they keep the depth-first order, and the same ensemble's branch and bound walked by
    limited discrepancy search at distinct budgets, beams, fallbacks and incumbents."""
    from experiments import CONFIG_DIR
    from experiments.closed_loop import load_closed_loop_config

    budget = load_closed_loop_config(CONFIG_DIR / "closed_loop_budget.yaml")
    study = load_closed_loop_config(CONFIG_DIR / name)
    assert study["base"] == budget["path"]
    assert (study["targets"], study["figure"]) == (budget["targets"], budget["figure"])
    section, base = study["sections"]["mismatch"], budget["sections"]["mismatch"]
    for key in ("env", "physics", "env_kwargs", "task_seeds", "env_seeds", "env_seed_stride",
                "reference", "versus"):  # fmt: skip
        assert section[key] == base[key], key
    by_name = {e["name"]: e for e in base["policies"]}
    runs = by_name["model ensemble + branch and bound 60 top 3"]["params"]["run"]
    searches = set()
    for entry in section["policies"]:
        params = entry["params"]
        if params.get("order") != "discrepancy":
            assert entry == by_name[entry["name"]]
            continue
        assert params["run"] == runs and params["first_found"] is False
        assert entry["env_kwargs"] == {"feedback": "open"}
        search = (params["lookahead"], params["top_k"], params.get("improve"))
        search += (params.get("fallback"), params.get("zero_decision"))
        assert search not in searches
        searches.add(search)
    assert len(searches) >= 5


def test_the_fresh_draws_and_pooled_studies_are_the_fallback_study_on_other_seeds():
    """closed_loop_fallback_draws.yaml and closed_loop_fallback_draws2.yaml run
    closed_loop_fallback.yaml's section but for its plant draws, seeds none of
    closed_loop_fallback's choices saw and none of each other's; closed_loop_fallback_pooled
    .yaml is the same section over the three runs' seeds, so that its units are theirs."""
    from experiments import CONFIG_DIR
    from experiments.benchmark import episode_units
    from experiments.closed_loop import load_closed_loop_config

    chosen, fresh, fresh2, pooled = (
        load_closed_loop_config(CONFIG_DIR / f"closed_loop_fallback{name}.yaml")
        for name in ("", "_draws", "_draws2", "_pooled")
    )
    seen = chosen["sections"]["mismatch"]
    for study in (fresh, fresh2, pooled):
        assert (study["base"], study["targets"], study["figure"]) == (
            chosen["base"],
            chosen["targets"],
            chosen["figure"],
        )
        section = study["sections"]["mismatch"]
        assert {k for k in section if section[k] != seen[k]} == {"env_seeds", "title"}
    drawn = [study["sections"]["mismatch"]["env_seeds"] for study in (chosen, fresh, fresh2)]
    assert drawn == [[0, 1, 2], [3, 4, 5], [6, 7, 8]]
    runs = (chosen, fresh, fresh2)
    separate = [u for study in runs for u in episode_units(study["sections"]["mismatch"])]
    units = episode_units(pooled["sections"]["mismatch"])
    assert {(u.key, u.fingerprint) for u in units} == {(u.key, u.fingerprint) for u in separate}
    assert len(units) == len(separate)
