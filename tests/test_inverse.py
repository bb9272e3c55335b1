"""The inverse problem on the default task: residuals, drift, friction, energy, solvers, events."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import simpson

import wag_gym as wg
from wag_gym.mechanics.hand import hand_dynamics, hand_energy
from wag_gym.modes import ContactMode


def _forces_vector(result, i):
    """f_A in the order of eq. 7 at instant i, and the sliding directions."""
    mode = ContactMode(result.modes[i])
    slide = [k for k in mode.contacts if mode.text[k] == "S"]
    roll = [k for k in mode.contacts if mode.text[k] == "R"]
    f = np.array([result.f_n[i, k] for k in slide + roll] + [result.f_t[i, k] for k in roll])
    slip = np.zeros(4)
    for k in slide:
        slip[k] = -np.sign(result.f_t[i, k]) if result.f_n[i, k] > 0 else 1.0
    return mode, f, slip


def _residuals(task, result):
    p = task.packed()
    Mo = np.array([task.object_mass, task.object_mass, task.object_inertia])
    go = np.array([task.object_mass * task.gravity[0], task.object_mass * task.gravity[1], 0.0])
    r12, r13 = [], []
    for i in range(len(result.t)):
        mode, f, slip = _forces_vector(result, i)
        mm = wg.mode_matrices(
            task,
            result.q[i],
            result.theta[i],
            mode,
            result.q_dot[i],
            result.theta_dot[i],
            slip=slip,
        )
        Ma, ga = hand_dynamics(p, result.theta[i], result.theta_dot[i])
        r12.append(np.abs(Mo * result.q_ddot[i] - mm.G_Amu @ f - go).max())
        r13.append(np.abs(Ma @ result.theta_ddot[i] - result.tau[i] + mm.J_Amu.T @ f + ga).max())
    return np.array(r12), np.array(r13)


def _energy(task, result, i):
    p = task.packed()
    T, V = hand_energy(p, result.theta[i], result.theta_dot[i])
    Mo = np.array([task.object_mass, task.object_mass, task.object_inertia])
    qd = result.q_dot[i]
    To = 0.5 * qd @ (Mo * qd)
    Vo = -task.object_mass * (task.gravity[0] * result.q[i, 0] + task.gravity[1] * result.q[i, 1])
    return T + V + To + Vo


def _per_segment_integral(result, values, stop=None):
    total = 0.0
    n = len(result.t) if stop is None else stop
    for s in np.unique(result.segment[:n]):
        idx = np.nonzero(result.segment[:n] == s)[0]
        total += simpson(values[idx], x=result.t[idx])
    return total


def test_rolling_plan_is_feasible_and_reaches_goal(task, rolling_plan):
    assert rolling_plan.feasible, rolling_plan.failure
    assert rolling_plan.t[-1] == pytest.approx(task.t_goal)
    assert np.allclose(rolling_plan.q[-1], task.q_goal, atol=1e-12)
    assert rolling_plan.cost > 0 and rolling_plan.events == []
    # eq. 31 with P = tau^T tau
    assert rolling_plan.cost == pytest.approx(
        simpson(np.sum(rolling_plan.tau**2, axis=1), x=rolling_plan.t), rel=1e-12
    )


@pytest.mark.parametrize("plan", ["rolling_plan", "sliding_plan"])
def test_newton_euler_residuals_eq_12_13(task, plan, request):
    result = request.getfixturevalue(plan)
    r12, r13 = _residuals(task, result)
    assert r12.max() < 1e-8
    assert r13.max() < 1e-8


def test_constraint_drift_over_full_plan(rolling_plan):
    contact = [1, 3]
    assert np.abs(rolling_plan.gap[:, contact]).max() < 1e-5
    assert np.abs(rolling_plan.slip_velocity[:, contact]).max() < 1e-5


def test_friction_laws(task, sliding_plan):
    r = sliding_plan
    mu = task.mu
    n_sliding_instants = 0
    for i in range(len(r.t)):
        mode = ContactMode(r.modes[i])
        for k in mode.contacts:
            assert r.f_n[i, k] >= -1e-7
            if mode.text[k] == "R":
                assert abs(r.f_t[i, k]) <= mu * r.f_n[i, k] + 1e-7  # QP tolerance 1e-9 |rhs|
            elif abs(r.slip_velocity[i, k]) > 1e-6:
                n_sliding_instants += 1
                assert r.f_t[i, k] == pytest.approx(
                    -mu * r.f_n[i, k] * np.sign(r.slip_velocity[i, k]), abs=1e-12
                )
    assert n_sliding_instants > 500


def test_work_energy_all_rolling(task, rolling_plan):
    r = rolling_plan
    work = _per_segment_integral(r, np.einsum("ij,ij->i", r.tau, r.theta_dot))
    dE = _energy(task, r, len(r.t) - 1) - _energy(task, r, 0)
    assert work == pytest.approx(dE, rel=1e-6)


def test_work_energy_with_sliding_equals_dissipation(task, sliding_plan):
    r = sliding_plan
    stop = int(np.searchsorted(r.t, r.events[0].time)) - 1  # before the first-link touch
    seg1 = np.nonzero(r.segment == 1)[0]
    assert stop > seg1[0] + 100
    work = _per_segment_integral(r, np.einsum("ij,ij->i", r.tau, r.theta_dot), stop)
    dE = _energy(task, r, stop - 1) - _energy(task, r, 0)
    sliding = np.array([[m[k] == "S" for k in range(4)] for m in r.modes])
    diss = _per_segment_integral(
        r, np.sum(task.mu * r.f_n * np.abs(r.slip_velocity) * sliding, axis=1), stop
    )
    assert diss > 0.01 * abs(work)
    assert work - dE == pytest.approx(diss, rel=0.01)


@pytest.mark.parametrize("solver", ["daqp", "quadprog"])
def test_closed_form_forces_agree_with_qpsolvers(task, grasp, solver):
    for modes, times in ((["-R-R"], []), (["-R-R", "-R-S"], [1.0])):
        fast = wg.evaluate_plan(task, modes, times, theta0=grasp.theta)
        ref = wg.evaluate_plan(
            task, modes, times, theta0=grasp.theta, engine="reference", solver=solver
        )
        n = len(ref.t)
        assert n > 1500
        for name in ("theta", "theta_dot", "tau", "f_n", "f_t"):
            a, b = getattr(fast, name)[:n], getattr(ref, name)[:n]
            assert np.abs(a - b).max() <= 1e-8 * max(1.0, np.abs(b).max()), name
        assert np.allclose(
            fast.smallest_singular_values[:n], ref.smallest_singular_values[:n], atol=1e-9
        )
        assert np.allclose(fast.min_principal_minor[:n], ref.min_principal_minor[:n], atol=1e-9)
        if ref.feasible:
            assert fast.cost == pytest.approx(ref.cost, rel=1e-8)


def test_contact_event_joins_first_link_without_penetration(task, sliding_plan):
    r = sliding_plan
    assert r.feasible, r.failure
    assert len(r.events) == 1
    ev = r.events[0]
    assert ev.link == 2 and ev.joined_as == "S" and ev.mode_after == "-RSS" and ev.admissible
    assert ev.normal_velocity < 0  # it was approaching
    assert 0 <= ev.penetration <= abs(ev.normal_velocity) * task.dt + 1e-9
    after = r.t >= ev.time
    assert all(m == "-RSS" for m, a in zip(r.modes, after) if a)
    assert r.gap[:, 2].min() >= -ev.penetration - 1e-9  # never deeper than at detection
    assert abs(r.gap[-1, 2]) < 1e-6  # stabilised onto the surface
    # before the touch link 2 was clear of the object
    assert np.all(r.gap[~after, 2] > 0)


def test_event_into_infeasible_mode_fails_the_plan(task):
    """The least-torque grasp lets finger 1's first link hit the object while rolling."""
    theta = np.radians([118.73076801, -66.37753855, 54.93507329, 69.75463401])
    r = wg.evaluate_plan(task, ["-R-R"], [], theta0=theta)
    assert not r.feasible
    assert r.failure.code == 23 and r.failure.link == 0
    assert r.events and r.events[0].link == 0 and r.events[0].mode_after == "SR-R"
    assert not r.events[0].admissible
    assert r.failure.time == pytest.approx(r.events[0].time)


def test_redundant_sliding_finger_stops_at_switch(task, grasp):
    """Null-space damping: a sliding finger does not keep moving when the object stops."""
    r = wg.evaluate_plan(task, ["-R-R", "-R-S"], [1.0], theta0=grasp.theta)
    theta1 = r.theta[np.nonzero(r.segment == 1)[0][0]]
    # -R-S has 3 rows for 4 joints: finger 2 is redundant; the segment ends before the touch
    r2 = wg.solve_segment(task, "-R-S", 1.0, 1.7, theta1)
    assert r2.feasible and not r2.events
    assert np.abs(r2.theta_dot[-1]).max() < 1e-3
    undamped = wg.solve_segment(
        task, "-R-S", 1.0, 1.7, theta1, settings=wg.SolverSettings(null_damping=0.0)
    )
    assert np.abs(undamped.theta_dot[-1]).max() > 10 * np.abs(r2.theta_dot[-1]).max()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(modes=["-R-R"], switch_times=[1.0]), "one more mode"),
        (dict(modes=["-R-R", "-R-R"], switch_times=[2.5]), "increase strictly"),
        (dict(modes=["-R-R", "-R-R"], switch_times=[float("nan")]), "not finite"),
        (dict(modes=["-R-X"], switch_times=[]), "malformed contact mode"),
        (dict(modes=["RR-R"], switch_times=[]), "inconsistent with the contacts"),
        (
            dict(modes=["-R-R"], switch_times=[], theta0=[0.1, 0.2]),
            r"theta0 must have shape \(4,\)",
        ),
        (dict(modes=["-R-R"], switch_times=[], theta0=[0.1, np.nan, 0, 0]), "finite"),
    ],
)
def test_bad_plans_raise_clear_errors(task, grasp, kwargs, match):
    kwargs.setdefault("theta0", grasp.theta)
    with pytest.raises(ValueError, match=match):
        wg.evaluate_plan(task, **kwargs)


def test_bad_segment_inputs(task, grasp):
    with pytest.raises(ValueError, match="t1 > t0"):
        wg.solve_segment(task, "-R-R", 1.0, 1.0, grasp.theta)
    with pytest.raises(ValueError, match="theta_dot"):
        wg.solve_segment(task, "-R-R", 0.0, 1.0, grasp.theta, theta_dot=[np.inf, 0, 0, 0])
    with pytest.raises(ValueError, match="engine"):
        wg.solve_segment(task, "-R-R", 0.0, 1.0, grasp.theta, engine="fast")
    with pytest.raises(ValueError, match="QP solver"):
        wg.solve_segment(task, "-R-R", 0.0, 0.1, grasp.theta, engine="reference", solver="nope")
