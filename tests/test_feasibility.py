"""The compiled verdict of (22)-(28) and eq. 32 at a state, and the environment's action masks.

:func:`wag_gym.mechanics.feasibility.mode_verdicts` is checked against two independent
evaluations at states reached by ``env.step`` on the default task and on seeded tasks:

* the pipeline composed step by step from the public pieces (sliding directions from
  ``joint_acceleration`` and ``slip_direction``, ``mode_matrices``, ``condition_checks``,
  ``solve_forces_closed_form``): the same numerics, so the numbers must be identical;
* numpy and qpsolvers (``pinv`` for eq. 33, ``svd`` for (24)-(27), ``det`` for the minors of
  eq. 28, the QP of eq. 32): the same verdict and close numbers.

Every failure kind except eq. 22 (four links cannot make more than four contacts) is reached:
eq. 23-24 and the force failures at the tasks' own friction, eq. 28 and the QP failure at other
friction coefficients, and eq. 25-27 with contact records edited so that one matrix loses rank.
"""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pytest

from wag_gym.envs.task_family import seeded_task
from wag_gym.mechanics.assembly import assemble, friction_matrix, row_layout
from wag_gym.mechanics.contact import (
    CF_GN,
    CF_GT,
    CF_JN,
    CF_JT,
    CF_VT,
    N_FIELDS,
    contact_kinematics,
)
from wag_gym.mechanics.feasibility import (
    check_feasibility,
    check_feasibility_batch,
    mode_matrices,
    mode_verdict,
    mode_verdicts,
)
from wag_gym.mechanics.forces import (
    FORCE_FRICTION,
    FORCE_OK,
    FORCE_TENSILE,
    solve_forces_closed_form,
    solve_forces_qp,
)
from wag_gym.mechanics.hand import hand_dynamics
from wag_gym.mechanics.instant import (
    S_BAUMGARTE,
    S_NULL_DAMPING,
    S_RANK_TOL,
    condition_checks,
    counting_condition,
    joint_acceleration,
    slip_direction,
)
from wag_gym.mechanics.inverse import SolverSettings
from wag_gym.modes import N_MODES, SLIDE, ContactMode, decode_mode, is_canonical, modes_for_contacts
from wag_gym.task import DEFAULT_TASK

SETTINGS = SolverSettings()
S = SETTINGS.vector()
NAN4 = (np.nan,) * 4


def _rest(task):
    return np.asarray(task.q_goal) - np.asarray(task.q_start)


def _reference_mask(env) -> np.ndarray:
    """``action_masks()`` built mode by mode with ``check_feasibility`` (the rule as documented)."""
    contacts = env.mode.contacts
    canon = [i for i in range(N_MODES) if is_canonical(i, contacts)]
    mask = np.zeros(N_MODES, dtype=bool)
    counting = np.zeros(N_MODES, dtype=bool)
    for i in canon:
        mode = decode_mode(i, contacts)
        if counting_condition(mode.codes):
            continue
        counting[i] = True
        mask[i] = check_feasibility(mode=mode, **env._check_args()).feasible
    if not mask.any():
        mask = counting if counting.any() else np.isin(np.arange(N_MODES), canon)
    return mask


@pytest.fixture(scope="module")
def visited():
    """Switching states of episodes of random feasible actions, with the masks seen there.

    Returns:
        ``(states, masks)``: states ``(task, q, theta, theta_dot, contacts)``; per state and
        ``mask_forces`` in (True, False), ``(env.action_masks(), reference mask)``.
    """
    rng = np.random.default_rng(0)
    env = gym.make("WholeArmGrasp-v0", physics="model").unwrapped
    states, masks = [], []
    for task_seed in (None, 0, 1, 2):
        options = None if task_seed is None else {"task_seed": task_seed}
        for _ in range(3):
            env.reset(seed=0, options=options)
            done = False
            while not done:
                states.append(
                    (env.task, env.q_nominal, env.theta.copy(), env.theta_dot.copy(), env.mode)
                )
                for forces in (True, False):
                    env.mask_forces = forces
                    masks.append((env.action_masks(), _reference_mask(env)))
                env.mask_forces = True
                valid = np.flatnonzero(masks[-2][0])
                action = (int(rng.choice(valid)), np.array([rng.uniform()], np.float32))
                _, _, done, _, _ = env.step(action)
    env.close()
    return states, masks


def _slip(task, q, theta, theta_dot, mode):
    """Sliding directions at rest by the rule of ``slip_direction`` (eq. 10), from public pieces."""
    p = task.packed()
    C = np.zeros((4, N_FIELDS))
    zero = np.zeros(3)
    thdd, _ = joint_acceleration(p, mode.codes, q, zero, zero, theta, theta_dot, C, S)
    GA, JA, *_ = assemble(mode.codes, C, np.ones(4), task.mu)
    slip = np.zeros(4)
    for k in mode.contacts:
        if mode.text[k] == "S":
            slip[k] = slip_direction(k, C, zero, thdd, _rest(task), JA, GA, 0.0, S)
    return slip


def _composed(task, q, theta, theta_dot, mode, forces):
    """(code, sv, minor) by the public pieces called one after the other."""
    if counting_condition(mode.codes):
        return counting_condition(mode.codes), NAN4, np.nan
    slip = _slip(task, q, theta, theta_dot, mode)
    mm = mode_matrices(task, q, theta, mode, theta_dot=theta_dot, slip=slip)
    Ma, _ = hand_dynamics(task.packed(), theta, theta_dot)
    Mo = np.array([task.object_mass, task.object_mass, task.object_inertia])
    code, sv, minor = condition_checks(mm.G_A, mm.J_A, mm.G_Amu, mm.J_Amu, Ma, Mo, S)
    if code == 0 and forces:
        go = task.object_mass * np.array([task.gravity[0], task.gravity[1], 0.0])
        _, status, _ = solve_forces_closed_form(
            mm.G_Amu, mm.B_mu, -go, mode.n_sliding, mode.n_rolling
        )
        code = {FORCE_OK: 0, FORCE_TENSILE: 102, FORCE_FRICTION: 103}.get(int(status), 101)
    return code, tuple(sv), minor


def _records(task, q, theta, theta_dot):
    C = np.zeros((4, N_FIELDS))
    for k in range(4):
        contact_kinematics(task.packed(), q, np.zeros(3), theta, theta_dot, k, C[k])
    return C


def _numpy_verdict(task, codes, C, theta, theta_dot, forces):
    """(code, sv, minor) with numpy and qpsolvers on the contact records ``C`` (at rest)."""
    if counting_condition(codes):
        return counting_condition(codes), NAN4, np.nan
    mu = task.mu
    GA, JA, _, _, bias, vel, gap = assemble(codes, C, np.ones(4), mu)
    lam, kn = S[S_BAUMGARTE], S[S_NULL_DAMPING]
    Jp = np.linalg.pinv(JA)
    thdd = Jp @ (bias + 2 * lam * vel + lam**2 * gap) - kn * (np.eye(4) - Jp @ JA) @ theta_dot
    slip = np.zeros(4)
    for k in range(4):
        if codes[k] == SLIDE:
            slip[k] = slip_direction(k, C, np.zeros(3), thdd, _rest(task), JA, GA, 0.0, S)
    GA, JA, GAmu, JAmu, *_ = assemble(codes, C, slip, mu)
    code, sv = 0, []
    for eq, X in zip((24, 25, 26, 27), (JA, JAmu, GA, GAmu)):
        if X.shape[0] > X.shape[1]:
            sv.append(0.0)
            code = code or eq
            continue
        s = np.linalg.svd(X, compute_uv=False)
        sv.append(s[-1])
        if s[-1] <= S[S_RANK_TOL] * max(1.0, s[0]):
            code = code or eq
    Ma, _ = hand_dynamics(task.packed(), theta, theta_dot)
    Mo = np.array([task.object_mass, task.object_mass, task.object_inertia])
    A = GA.T @ np.diag(1 / Mo) @ GAmu + JA @ np.linalg.inv(Ma) @ JAmu.T
    scale = max(1.0, np.abs(A).max())
    n = A.shape[0]
    minor = min(
        np.linalg.det(A[np.ix_(idx, idx)]) / scale**k
        for k in range(1, n + 1)
        for idx in itertools.combinations(range(n), k)
    )
    if minor <= 1e-12:
        code = code or 28
    if code == 0 and forces:
        _, _, n_s, n_r = row_layout(codes)
        B = friction_matrix(n_s, n_r, mu)
        rhs = -task.object_mass * np.array([task.gravity[0], task.gravity[1], 0.0])
        if solve_forces_qp(GAmu, B, rhs) is None:
            code = 101
            if GAmu.shape[1] == 3:  # a unique solution: which row of B_mu it violates
                code = 102 if np.argmin(B @ np.linalg.solve(GAmu, rhs)) < n_s + n_r else 103
    return code, tuple(sv), minor


def _assert_close(got, want):
    code, sv, minor = got
    assert code == want[0]
    np.testing.assert_allclose(sv, want[1], rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(minor, want[2], rtol=1e-6, atol=1e-9)


def _verdicts(task, q, theta, theta_dot, modes, forces):
    codes = np.array([m.codes for m in modes])
    return mode_verdicts(
        task.packed(), codes, q, np.zeros(3), np.zeros(3), theta, theta_dot, _rest(task), S, forces
    )


def test_states_have_two_and_three_contacts(visited):
    contacts = [len(s[4].contacts) for s in visited[0]]
    assert set(contacts) == {2, 3} and len(contacts) >= 20


def test_verdicts_agree_with_the_composed_pipeline_and_numpy(visited):
    states, _ = visited
    seen = set()
    for (task, q, theta, theta_dot, mode), mu in itertools.product(states, (None, 0.01, 2.0)):
        task = task if mu is None else task.replace(mu=mu)
        modes = modes_for_contacts(mode.contacts)
        C = _records(task, q, theta, theta_dot)
        for forces in (False, True):
            codes, sv, minors = _verdicts(task, q, theta, theta_dot, modes, forces)
            for i, m in enumerate(modes):
                got = (int(codes[i]), tuple(sv[i]), minors[i])
                want = _composed(task, q, theta, theta_dot, m, forces)
                assert got[0] == want[0], (m, mu, forces)
                np.testing.assert_array_equal(got[1], want[1])
                np.testing.assert_array_equal(got[2], want[2])
                _assert_close(got, _numpy_verdict(task, m.codes, C, theta, theta_dot, forces))
                report = check_feasibility(task, q, theta, m, theta_dot=theta_dot, forces=forces)
                assert (report.code, report.feasible) == (got[0], got[0] == 0)
                np.testing.assert_array_equal(report.smallest_singular_values, got[1])
                np.testing.assert_array_equal(report.min_principal_minor, got[2])
                seen.add(got[0])
    assert seen >= {0, 23, 24, 28, 101, 102, 103}, seen


@pytest.mark.parametrize("edit, code", [("J_Amu", 25), ("G_A", 26), ("G_Amu", 27)])
def test_rank_failures_of_edited_records(visited, edit, code):
    """One matrix loses rank: the sliding row or column becomes the rolling link's normal one."""
    task, q, theta, theta_dot, mode = visited[0][0]
    assert mode.text == "-R-R"
    codes = ContactMode("-S-R").codes
    C = _records(task, q, theta, theta_dot)
    C[1, CF_VT] = 1.0  # link 1 slides forwards: U_TS = -mu (eq. 10-11)
    if edit == "J_Amu":  # J_NS + U_TS J_TS = J_NR
        C[1, CF_JT : CF_JT + 4] = (C[1, CF_JN : CF_JN + 4] - C[3, CF_JN : CF_JN + 4]) / task.mu
    elif edit == "G_A":  # G_NS = G_NR
        C[1, CF_GN : CF_GN + 3] = C[3, CF_GN : CF_GN + 3]
    else:  # G_NS + U_TS G_TS = G_NR
        C[1, CF_GT : CF_GT + 3] = (C[1, CF_GN : CF_GN + 3] - C[3, CF_GN : CF_GN + 3]) / task.mu
    Ma, _ = hand_dynamics(task.packed(), theta, theta_dot)
    args = (np.zeros(3), theta_dot, _rest(task), S, True)
    got = mode_verdict(task.packed(), codes, C, Ma, *args)
    _assert_close(got, _numpy_verdict(task, codes, C, theta, theta_dot, True))
    assert got[0] == code


def test_masks_equal_the_mode_by_mode_rule(visited):
    _, masks = visited
    for got, want in masks:
        assert got.dtype == bool and got.shape == (N_MODES,)
        np.testing.assert_array_equal(got, want)
    assert len({tuple(m) for m, _ in masks}) > 2  # the masks do change along the episodes


def test_masks_fall_back_to_the_counting_conditions():
    env = gym.make("WholeArmGrasp-v0", physics="model").unwrapped
    env.reset(seed=0)
    env.task = DEFAULT_TASK.replace(mu=0.01)  # no mode holds the object
    mask = env.action_masks()
    assert set(np.flatnonzero(mask)) == {0, 2, 8}  # -R-R, -S-R, -R-S pass (22)-(23)
    np.testing.assert_array_equal(mask, _reference_mask(env))


def test_wrappers_decode_with_the_masks():
    box = gym.make("WholeArmGraspBox-v0", physics="model")
    box.reset(seed=0)
    allowed = np.flatnonzero(box.unwrapped.action_masks())
    scores = -np.ones(N_MODES + 1)
    scores[3] = 1.0  # the best score on a masked-out index
    scores[allowed[-1]] = 0.5
    assert box.get_wrapper_attr("action")(scores)[0] == allowed[-1]
    disc = gym.make("WholeArmGraspDiscrete-v0", physics="model")
    disc.reset(seed=0)
    masks = disc.get_wrapper_attr("action_masks")()
    bins = disc.get_wrapper_attr("bins")
    np.testing.assert_array_equal(masks, np.repeat(box.unwrapped.action_masks(), bins))


def test_batch_checks_its_inputs():
    task, grasp = seeded_task(0)
    ok = np.array([ContactMode("-R-R").codes])
    check_feasibility_batch(task, task.q_start, grasp.theta, ok)
    for bad in (ok[0], ok + 3, ok.astype(float), np.zeros((1, 3), dtype=int)):
        with pytest.raises(ValueError, match="modes must be"):
            check_feasibility_batch(task, task.q_start, grasp.theta, bad)
    with pytest.raises(ValueError, match="theta must be finite"):
        check_feasibility_batch(task, task.q_start, np.full(4, np.nan), ok)
    empty = check_feasibility_batch(task, task.q_start, grasp.theta, np.zeros((0, 4), dtype=int))
    assert [a.shape for a in empty] == [(0,), (0, 4), (0,)]
