"""The mechanics of the decisions of issue 14: contact events that end a segment, continuing a
segment from a moving state, the null-space motion of a redundant mode, switching on the move.

Every decision is held to the physics checks of ``test_inverse``: the Newton-Euler residuals of
eq. 12/13, the work-energy balance with sliding dissipation, and the numpy reference engine.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_inverse import _energy, _per_segment_integral, _residuals

import wag_gym as wg
from wag_gym.mechanics.contact import CF_S, N_FIELDS, contact_kinematics
from wag_gym.mechanics.instant import NULL_SPEED, null_direction
from wag_gym.mechanics.inverse import (
    can_switch,
    concatenate_results,
    continue_segment,
    inelastic_touch,
    solve_segment,
    switch_refusal,
)
from wag_gym.modes import ContactMode, modes_for_contacts
from wag_gym.trajectory import nominal_pose, segment_state, segment_state_bc, switch_velocities

# The sliding plan of conftest (-R-R to 1 s, then -R-S) cost this much before the decisions
# existed (commit f1bc2b4); the defaults must keep it.
SLIDING_PLAN_COST_F1BC2B4 = 128.19026932385316


def _theta_at(task, grasp, t_switch):
    return solve_segment(task, "-R-R", 0.0, t_switch, grasp.theta).theta[-1]


def _energy_gap(task, r, stop=None):
    """``(work - dE, sliding dissipation)`` over ``r[:stop]`` (per-segment Simpson)."""
    n = len(r.t) if stop is None else stop
    work = _per_segment_integral(r, np.einsum("ij,ij->i", r.tau, r.theta_dot), n)
    dE = _energy(task, r, n - 1) - _energy(task, r, 0)
    sliding = np.array([[m[k] == "S" for k in range(4)] for m in r.modes])
    diss = _per_segment_integral(
        r, np.sum(task.mu * r.f_n * np.abs(r.slip_velocity) * sliding, axis=1), n
    )
    return work, work - dE, diss


def _before_touch(r):
    """Instants before the first contact event (its inelastic touch dissipates energy)."""
    if not r.events:
        return len(r.t)
    return int(np.searchsorted(r.t, r.events[0].time)) - 1


def _assert_physics(task, r, stop=None, min_dissipation=0.01):
    r12, r13 = _residuals(task, r)
    n = _before_touch(r) if stop is None else stop
    assert r12[:n].max() < 1e-8
    assert r13[:n].max() < 1e-8
    work, lost, diss = _energy_gap(task, r, n)
    assert diss > min_dissipation * abs(work)
    assert lost == pytest.approx(diss, rel=0.01)
    return r12[:n].max(), r13[:n].max(), lost / diss - 1.0


# --- defaults ------------------------------------------------------------------------------


def test_defaults_reproduce_today_bit_for_bit(task, grasp, sliding_plan):
    assert sliding_plan.cost == pytest.approx(SLIDING_PLAN_COST_F1BC2B4, rel=1e-13)
    theta1 = _theta_at(task, grasp, 1.0)
    base = solve_segment(task, "-R-S", 1.0, 2.0, theta1)
    explicit = solve_segment(
        task,
        "-R-S",
        1.0,
        2.0,
        theta1,
        np.zeros(4),
        t_a=1.0,
        t_b=2.0,
        v_start=np.zeros(3),
        v_end=np.zeros(3),
        null_motion=0.0,
        on_event="join",
        touch=False,
    )
    for name in ("t", "q", "theta", "theta_dot", "theta_ddot", "tau", "f_n", "f_t", "gap"):
        assert np.array_equal(getattr(base, name), getattr(explicit, name)), name
    assert base.cost == explicit.cost and base.events == explicit.events
    assert base.start_jumps == [0.0] and base.null_motions == [0.0]
    assert not base.stopped and base.contacts_after == (1, 2, 3)
    # the summaries of the join rule keep their layout
    assert "ends_segment" not in base.summary()["events"][0]


def test_segment_state_bc_is_the_hermite_quintic():
    q_a, q_b = np.array([0.1, 0.3, 0.2]), np.array([-0.05, 0.2, 0.0])
    v_a, v_b = np.array([0.2, -0.1, 0.3]), np.array([-0.3, 0.05, -0.2])
    t_a, t_b = 0.4, 1.3
    for v0, v1 in ((v_a, v_b), (np.zeros(3), np.zeros(3))):
        q0, qd0, qdd0 = segment_state_bc(q_a, q_b, v0, v1, t_a, t_b, t_a)
        q1, qd1, qdd1 = segment_state_bc(q_a, q_b, v0, v1, t_a, t_b, t_b)
        assert np.allclose(q0, q_a, atol=1e-15) and np.allclose(q1, q_b, atol=1e-15)
        assert np.allclose(qd0, v0, atol=1e-14) and np.allclose(qd1, v1, atol=1e-14)
        assert np.allclose(qdd0, 0, atol=1e-13) and np.allclose(qdd1, 0, atol=1e-13)
        h = 1e-6
        for t in np.linspace(t_a + 0.01, t_b - 0.01, 7):
            qm, qdm, _ = segment_state_bc(q_a, q_b, v0, v1, t_a, t_b, t - h)
            qp, qdp, _ = segment_state_bc(q_a, q_b, v0, v1, t_a, t_b, t + h)
            _, qd, qdd = segment_state_bc(q_a, q_b, v0, v1, t_a, t_b, t)
            assert np.allclose((qp - qm) / (2 * h), qd, atol=1e-8)
            assert np.allclose((qdp - qdm) / (2 * h), qdd, atol=1e-6)
    for t in np.linspace(t_a, t_b, 11):  # rest to rest: the same arithmetic as eq. 29-30
        for a, b in zip(
            segment_state_bc(q_a, q_b, np.zeros(3), np.zeros(3), t_a, t_b, t),
            segment_state(q_a, q_b, t_a, t_b, t),
        ):
            assert np.array_equal(a, b)
    v0, v1 = switch_velocities([0, 0.3, 0.35], [0, 0.15, 0], 2.0, 0.0, 1.0)
    assert np.array_equal(v0, np.zeros(3)) and np.allclose(v1, [0, -0.075, -0.175])
    v0, v1 = switch_velocities([0, 0.3, 0.35], [0, 0.15, 0], 2.0, 1.0, 2.0)
    assert np.allclose(v0, [0, -0.075, -0.175]) and np.array_equal(v1, np.zeros(3))


# --- 1. a contact event ends the segment ---------------------------------------------------


@pytest.fixture(scope="module")
def stopped(task, grasp):
    """-R-S from 1 s under the stop rule: finger 2's first link touches at 1.75 s."""
    theta1 = _theta_at(task, grasp, 1.0)
    join = solve_segment(task, "-R-S", 1.0, 2.0, theta1)
    stop = solve_segment(task, "-R-S", 1.0, 2.0, theta1, on_event="stop")
    return join, stop


def test_stop_rule_ends_the_segment_at_the_touch(task, stopped):
    join, stop = stopped
    assert stop.feasible and stop.stopped
    (ev,) = stop.events
    assert ev.ends_segment and ev.link == 2 and ev.joined_as is None and ev.mode_after is None
    assert ev.admissible and ev.joint_velocity_jump == 0.0
    assert ev.contacts_after == (1, 2, 3) and stop.contacts_after == (1, 2, 3)
    assert ev.time == join.events[0].time == stop.t[-1]
    assert ev.normal_velocity < 0 and 0 <= ev.penetration <= -ev.normal_velocity * task.dt + 1e-9
    assert stop.gap[-1, 2] == pytest.approx(-ev.penetration)
    assert np.all(stop.gap[:-1, 2] > 0)
    assert all(m == "-R-S" for m in stop.modes)  # the touch instant is solved in the old mode
    # up to the touch it is the join rule's segment, state included at the touch
    n = len(stop.t)
    for name in ("theta", "theta_dot", "tau", "f_n", "f_t"):
        assert np.array_equal(getattr(stop, name)[: n - 1], getattr(join, name)[: n - 1]), name
    assert np.array_equal(stop.theta[-1], join.theta[n - 1])
    # the object keeps the segment's trajectory: it is moving at the touch
    assert np.abs(stop.q_dot[-1]).max() > 0.05
    r12, r13 = _residuals(task, stop)
    assert r12.max() < 1e-8 and r13.max() < 1e-8
    summary = stop.summary()["events"][0]
    assert summary["ends_segment"] and summary["contacts_after"] == [1, 2, 3]


def test_stop_rule_in_the_reference_engine(task, grasp):
    theta1 = _theta_at(task, grasp, 1.5)
    # finger 2's first link touches at about 1.81 s with null_motion -1 (see below)
    fast = solve_segment(task, "-R-S", 1.5, 2.0, theta1, null_motion=-1.0, on_event="stop")
    ref = solve_segment(
        task, "-R-S", 1.5, 2.0, theta1, null_motion=-1.0, on_event="stop", engine="reference"
    )
    assert fast.stopped and ref.stopped and len(fast.t) == len(ref.t)
    assert fast.events[0].time == ref.events[0].time
    assert fast.events[0].penetration == pytest.approx(ref.events[0].penetration, abs=1e-12)
    for name in ("theta", "theta_dot", "tau", "f_n", "f_t"):
        a, b = getattr(fast, name), getattr(ref, name)
        assert np.abs(a - b).max() <= 1e-8 * max(1.0, np.abs(b).max()), name


# --- 2. continuing the segment from the moving touch state ---------------------------------


def test_every_mode_of_the_new_contact_set_can_follow(task, stopped):
    join, stop = stopped
    t1 = stop.t[-1]
    outcomes = {}
    for mode in modes_for_contacts(stop.contacts_after):
        c = solve_segment(
            task,
            mode,
            t1,
            2.0,
            stop.theta[-1],
            stop.theta_dot[-1],
            t_a=1.0,
            t_b=2.0,
            touch=True,
        )
        outcomes[str(mode)] = c.feasible
        assert c.t[0] == t1 and np.array_equal(c.q[0], stop.q[-1])
        assert np.array_equal(c.q_dot[0], stop.q_dot[-1])  # the same object trajectory
    # the counting conditions (22)-(23) leave -RSS (the join rule's choice) and -SSS (3S)
    assert {m for m, ok in outcomes.items() if ok} == {"-RSS", "-SSS"}


def test_continuation_reproduces_the_join_rule(task, stopped):
    """-RSS after the stop with the inelastic touch is exactly what the join rule does."""
    join, stop = stopped
    n = len(stop.t)
    c = solve_segment(
        task, "-RSS", stop.t[-1], 2.0, stop.theta[-1], stop.theta_dot[-1], t_a=1.0, t_b=2.0,
        touch=True, segment_index=1,
    )  # fmt: skip
    assert c.feasible and len(c.t) == len(join.t) - n + 1
    assert c.start_jumps[0] == pytest.approx(join.events[0].joint_velocity_jump, rel=1e-9)
    assert np.abs(c.q - join.q[n - 1 :]).max() < 1e-12
    for name, tol in (("theta", 1e-12), ("theta_dot", 1e-10), ("tau", 1e-10)):
        assert np.abs(getattr(c, name) - getattr(join, name)[n - 1 :]).max() < tol, name
    whole = concatenate_results([stop, c])
    assert whole.feasible and whole.start_jumps == [0.0, c.start_jumps[0]]
    assert whole.contacts_after == (1, 2, 3) and not whole.stopped
    assert [pl.t_a for pl in whole.polynomials] == [1.0, 1.0]
    # the convenience wrapper does the same from the stopped result alone
    again = continue_segment(task, stop, "-RSS", on_event="join")
    assert np.array_equal(again.theta, c.theta) and np.array_equal(again.tau, c.tau)
    assert again.segment[0] == 1 and again.polynomials[0].t_b == 2.0
    with pytest.raises(ValueError, match="contacts after the touch"):
        continue_segment(task, stop, "-R-S")
    with pytest.raises(ValueError, match="stopped"):
        continue_segment(task, c, "-RSS")


@pytest.mark.parametrize("null_motion", [0.0, 0.5, -0.5])
def test_continued_3s_keeps_the_physics(task, stopped, null_motion):
    """3S after the touch (the new link slides): the touch and Baumgarte close the new rows."""
    _, stop = stopped
    c = solve_segment(
        task,
        "-SSS",
        stop.t[-1],
        2.0,
        stop.theta[-1],
        stop.theta_dot[-1],
        t_a=1.0,
        t_b=2.0,
        touch=True,
        null_motion=null_motion,
    )
    assert c.feasible, c.failure
    # inelastic touch: the new contact's normal velocity vanishes at once; gap -> 0
    mm = wg.mode_matrices(task, c.q[0], c.theta[0], "-SSS", c.q_dot[0], c.theta_dot[0])
    v = mm.G_A.T @ c.q_dot[0] - mm.J_A @ c.theta_dot[0]
    assert np.abs(v).max() < 1e-12
    assert c.gap[0, 2] < 0 and abs(c.gap[-1, 2]) < 1e-8 and abs(c.gap[100, 2]) < 1e-6
    assert np.abs(c.gap[:, 1:]).max() <= abs(c.gap[0, 2]) + 1e-12
    _assert_physics(task, c)
    if null_motion == 0.5:  # the continuation from the moving state in the reference engine
        ref = solve_segment(
            task, "-SSS", stop.t[-1], 2.0, stop.theta[-1], stop.theta_dot[-1], t_a=1.0,
            t_b=2.0, touch=True, null_motion=null_motion, engine="reference",
        )  # fmt: skip
        n = min(len(ref.t), _before_touch(c))
        assert n > 150
        for name in ("theta", "theta_dot", "tau", "f_n"):
            a, b = getattr(c, name)[:n], getattr(ref, name)[:n]
            assert np.abs(a - b).max() <= 1e-8 * max(1.0, np.abs(b).max()), name


def test_inelastic_touch_satisfies_the_rows(task, stopped):
    _, stop = stopped
    for mode in ("-RSS", "-SSS"):
        thd, jump = inelastic_touch(
            task, mode, stop.q[-1], stop.q_dot[-1], stop.theta[-1], stop.theta_dot[-1]
        )
        mm = wg.mode_matrices(task, stop.q[-1], stop.theta[-1], mode, stop.q_dot[-1], thd)
        assert np.abs(mm.G_A.T @ stop.q_dot[-1] - mm.J_A @ thd).max() < 1e-12
        assert jump == pytest.approx(np.linalg.norm(thd - stop.theta_dot[-1]))
        # the smallest change: it lies in the row space of J_A
        d = thd - stop.theta_dot[-1]
        assert np.allclose(mm.J_A.T @ np.linalg.lstsq(mm.J_A.T, d, rcond=None)[0], d, atol=1e-12)


# --- 3. redundancy: the null-space motion --------------------------------------------------


def test_null_direction_spans_the_null_space_and_has_the_tip_sign(task, grasp):
    p = task.packed()
    theta = _theta_at(task, grasp, 1.5)
    q = nominal_pose(task.q_start, task.q_goal, task.t_goal, 1.5)
    for mode, slider in (("-R-S", 3), ("-S-R", 1)):
        codes = ContactMode(mode).codes
        C = np.zeros((4, N_FIELDS))
        for k in ContactMode(mode).contacts:
            contact_kinematics(p, q, np.zeros(3), theta, np.zeros(4), k, C[k])
        n = null_direction(p, codes, q, theta, C)
        mm = wg.mode_matrices(task, q, theta, mode)
        assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-14)
        assert np.abs(mm.J_A @ n).max() < 1e-12
        # positive: with the object held still, the sliding contact moves toward the tip
        rec = np.zeros(N_FIELDS)
        h = 1e-6
        s = []
        for sgn in (-1, 1):
            contact_kinematics(p, q, np.zeros(3), theta + sgn * h * n, np.zeros(4), slider, rec)
            s.append(rec[CF_S])
        assert (s[1] - s[0]) / (2 * h) > 1e-3
    # no null space (4 rows): the decision is a no-op
    codes = ContactMode("-R-R").codes
    C = np.zeros((4, N_FIELDS))
    for k in (1, 3):
        contact_kinematics(p, q, np.zeros(3), theta, np.zeros(4), k, C[k])
    assert np.array_equal(null_direction(p, codes, q, theta, C), np.zeros(4))


def test_null_motion_is_a_no_op_without_null_space(task, grasp):
    base = solve_segment(task, "-R-R", 0.0, 0.5, grasp.theta)
    steered = solve_segment(task, "-R-R", 0.0, 0.5, grasp.theta, null_motion=1.0)
    assert np.array_equal(base.theta, steered.theta) and base.cost == steered.cost
    assert steered.null_motions == [1.0]
    with pytest.raises(ValueError, match="null_motion"):
        solve_segment(task, "-R-S", 1.0, 2.0, grasp.theta, null_motion=1.5)


@pytest.fixture(scope="module")
def steered(task, grasp):
    """-R-S after 1.5 s of rolling with null_motion -0.3, 0, +0.3 (all three feasible)."""
    theta = _theta_at(task, grasp, 1.5)
    return {
        nm: solve_segment(task, "-R-S", 1.5, 2.0, theta, null_motion=nm) for nm in (-0.3, 0.0, 0.3)
    }


def test_slide_direction_follows_the_sign(task, steered):
    for r in steered.values():
        assert r.feasible, r.failure
    i = 200  # 0.2 s into the segment
    ds = {nm: r.contact_position[i, 3] - r.contact_position[0, 3] for nm, r in steered.items()}
    assert ds[0.3] > 2e-3 and ds[-0.3] < -2e-3  # toward the tip / toward the joint
    assert ds[-0.3] < ds[0.0] < ds[0.3]
    # the contact moves along the link the parameter's way at every instant (before a touch)
    for nm, sign in ((0.3, 1.0), (-0.3, -1.0)):
        r = steered[nm]
        rate = np.diff(r.contact_position[: _before_touch(r), 3])
        assert np.all(np.sign(rate[5:]) == sign)
    # the null-space speed reaches the target (rate null_damping = 20/s)
    r = steered[0.3]
    p = wg.DEFAULT_TASK.packed()
    C = np.zeros((4, N_FIELDS))
    j = 250
    for k in (1, 3):
        contact_kinematics(p, r.q[j], r.q_dot[j], r.theta[j], r.theta_dot[j], k, C[k])
    n = null_direction(p, ContactMode("-R-S").codes, r.q[j], r.theta[j], C)
    assert r.theta_dot[j] @ n == pytest.approx(0.3 * NULL_SPEED, rel=0.1)


@pytest.mark.parametrize("null_motion", [-0.3, 0.3])
def test_null_motion_keeps_the_physics(task, steered, null_motion):
    _assert_physics(task, steered[null_motion])


def test_null_motion_toward_the_joint_after_one_second(task, grasp):
    """The brief's case: -R-S after 1 s of rolling. Toward the joint is feasible; toward the tip
    reverses the slip and the rolling partner (link 1) leaves its friction pyramid at once."""
    theta = _theta_at(task, grasp, 1.0)
    minus = solve_segment(task, "-R-S", 1.0, 2.0, theta, null_motion=-1.0)
    base = solve_segment(task, "-R-S", 1.0, 2.0, theta)
    assert minus.feasible
    assert minus.contact_position[300, 3] < base.contact_position[300, 3] - 0.03
    _assert_physics(task, minus)
    plus = solve_segment(task, "-R-S", 1.0, 2.0, theta, null_motion=0.3)
    assert not plus.feasible and plus.failure.code == 103 and plus.failure.link == 1


def test_null_motion_agrees_with_the_reference(task, steered, grasp):
    theta = _theta_at(task, grasp, 1.5)
    ref = solve_segment(task, "-R-S", 1.5, 2.0, theta, null_motion=0.3, engine="reference")
    fast = steered[0.3]
    assert ref.feasible and len(ref.t) == len(fast.t)
    for name in ("theta", "theta_dot", "tau", "f_n", "f_t"):
        a, b = getattr(fast, name), getattr(ref, name)
        assert np.abs(a - b).max() <= 1e-8 * max(1.0, np.abs(b).max()), name
    assert fast.cost == pytest.approx(ref.cost, rel=1e-8)


# --- 4. switching on the move --------------------------------------------------------------


@pytest.fixture(scope="module")
def on_the_move(task, grasp):
    """-R-R to 1.5 s, then -R-S, the object keeping the nominal velocity at the switch."""
    v0, v1 = switch_velocities(task.q_start, task.q_goal, task.t_goal, 0.0, 1.5)
    a = solve_segment(task, "-R-R", 0.0, 1.5, grasp.theta, v_start=v0, v_end=v1)
    v0, v1 = switch_velocities(task.q_start, task.q_goal, task.t_goal, 1.5, 2.0)
    b = solve_segment(
        task, "-R-S", 1.5, 2.0, a.theta[-1], a.theta_dot[-1], v_start=v0, v_end=v1,
        segment_index=1,
    )  # fmt: skip
    return a, b


def test_rolling_to_sliding_on_the_move(task, on_the_move):
    a, b = on_the_move
    assert a.feasible and b.feasible, (a.failure, b.failure)
    v = (np.asarray(task.q_goal) - np.asarray(task.q_start)) / task.t_goal
    assert np.allclose(a.q_dot[-1], v, atol=1e-12) and np.allclose(b.q_dot[0], v, atol=1e-12)
    assert np.abs(a.theta_dot[-1]).max() > 0.1  # the hand is moving at the switch
    assert np.allclose(b.q[-1], task.q_goal, atol=1e-12) and np.allclose(b.q_dot[-1], 0)
    whole = concatenate_results([a, b])
    assert whole.feasible
    assert np.abs(whole.slip_velocity[: len(a.t), [1, 3]]).max() < 1e-5  # rolling before
    _assert_physics(task, whole)
    # the reference engine agrees on the rolling part on the move
    ref = solve_segment(
        task, "-R-R", 0.0, 1.5, a.theta[0], v_start=np.zeros(3), v_end=a.q_dot[-1],
        engine="reference",
    )  # fmt: skip
    assert np.abs(ref.tau - a.tau).max() <= 1e-8 * max(1.0, np.abs(ref.tau).max())


def test_sliding_to_rolling_is_refused_while_slipping(task, grasp):
    v0, v = switch_velocities(task.q_start, task.q_goal, task.t_goal, 0.0, 1.0)
    a = solve_segment(task, "-R-R", 0.0, 1.0, grasp.theta, v_start=v0, v_end=v)
    # -R-S from 1 s on the move, switching again at 1.4 s while link 3 still slips
    r = solve_segment(
        task, "-R-S", 1.0, 1.4, a.theta[-1], a.theta_dot[-1], v_start=v, v_end=np.zeros(3),
        t_a=1.0, t_b=2.0,
    )  # fmt: skip
    assert r.feasible and abs(r.slip_velocity[-1, 3]) > 1e-2
    slip = r.slip_velocity[-1]
    assert not can_switch("-R-S", "-R-R", slip)
    assert "S->R on link 3" in switch_refusal("-R-S", "-R-R", slip)
    assert can_switch("-R-S", "-S-S", slip)  # R->S of link 1 is always possible
    assert can_switch("-R-R", "-R-S", np.zeros(4))
    assert can_switch("-R-S", "-R-R", np.zeros(4))  # at rest (eq. 30) any mode may follow
    assert not can_switch("-RSS", "-R-S", np.zeros(4))  # a release: contacts never break


def test_feasibility_at_the_moving_touch_state_matches_the_continuation(task, stopped):
    """What the env's masks would check at the touch: (22)-(28) and eq. 32 at the moving state
    (after each mode's inelastic touch) give the continuation's verdict at its first instant."""
    from wag_gym.mechanics.feasibility import check_feasibility

    _, stop = stopped
    verdicts = {}
    for mode in modes_for_contacts(stop.contacts_after):
        thd, _ = inelastic_touch(
            task, mode, stop.q[-1], stop.q_dot[-1], stop.theta[-1], stop.theta_dot[-1]
        )
        report = check_feasibility(
            task, stop.q[-1], stop.theta[-1], mode, stop.q_dot[-1], thd, stop.q_ddot[-1],
            forces=True,
        )  # fmt: skip
        c = continue_segment(task, stop, mode)
        first_ok = c.failure is None or c.failure.time > c.t[0]
        assert report.feasible == first_ok, str(mode)
        if not first_ok:
            assert report.code == int(c.failure.code), str(mode)
        verdicts[str(mode)] = report.code
    # the counting conditions (23) and the rank of J_A (24) leave the join rule's -RSS and 3S
    assert {m for m, code in verdicts.items() if code == 0} == {"-RSS", "-SSS"}
    assert {code for code in verdicts.values()} == {0, 23, 24}
