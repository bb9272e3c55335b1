"""Finite-difference checks of every Jacobian, the velocity-product terms and the hand dynamics."""

from __future__ import annotations

import numpy as np
import pytest

from wag_gym.mechanics.contact import (
    CF_BN,
    CF_BT,
    CF_EX,
    CF_GAP,
    CF_GN,
    CF_GT,
    CF_JN,
    CF_JT,
    CF_S,
    CF_VN,
    CF_VT,
    N_FIELDS,
    capsule_gap,
    contact_kinematics,
    point_ellipse_distance,
)
from wag_gym.mechanics.hand import hand_dynamics, hand_energy, link_frame, link_points

H = 1e-6


def _record(p, q, qd, th, thd, k):
    rec = np.zeros(N_FIELDS)
    contact_kinematics(p, q, qd, th, thd, k, rec)
    return rec


def _states(task, grasp, n=6, seed=0):
    """Random states near the grasp (so that the tangency lies on the links)."""
    r = np.random.default_rng(seed)
    for _ in range(n):
        q = np.asarray(task.q_start) + r.normal(0, [0.01, 0.01, 0.05])
        th = grasp.theta + r.normal(0, 0.05, 4)
        yield q, r.normal(0, 0.3, 3), th, r.normal(0, 0.8, 4)


@pytest.mark.parametrize("k", range(4))
def test_normal_rows_are_the_gap_gradient(task, grasp, k):
    """G_N = d gap / dq and -J_N = d gap / d theta (v_N = d gap / dt, eq. 15-16)."""
    p = task.packed()
    for q, qd, th, thd in _states(task, grasp):
        rec = _record(p, q, qd, th, thd, k)
        for i in range(3):
            dq = np.zeros(3)
            dq[i] = H
            fd = (
                _record(p, q + dq, qd, th, thd, k)[CF_GAP]
                - _record(p, q - dq, qd, th, thd, k)[CF_GAP]
            ) / (2 * H)
            assert fd == pytest.approx(rec[CF_GN + i], abs=1e-7)
        for j in range(4):
            dth = np.zeros(4)
            dth[j] = H
            fd = (
                _record(p, q, qd, th + dth, thd, k)[CF_GAP]
                - _record(p, q, qd, th - dth, thd, k)[CF_GAP]
            ) / (2 * H)
            assert fd == pytest.approx(-rec[CF_JN + j], abs=1e-7)
        # and the relative normal velocity is the gap rate
        fd = (
            _record(p, q + H * qd, qd, th + H * thd, thd, k)[CF_GAP]
            - _record(p, q - H * qd, qd, th - H * thd, thd, k)[CF_GAP]
        ) / (2 * H)
        assert fd == pytest.approx(rec[CF_VN], abs=1e-7)


def _object_point(q, body_point):
    c, s = np.cos(q[2]), np.sin(q[2])
    return q[:2] + np.array(
        [c * body_point[0] - s * body_point[1], s * body_point[0] + c * body_point[1]]
    )


def _link_point(p, th, k, local):
    bx, bz, alpha = link_frame(p, th, np.zeros(4), k)[:3]
    c, s = np.cos(alpha), np.sin(alpha)
    return np.array([bx + c * local[0] - s * local[1], bz + s * local[0] + c * local[1]])


@pytest.mark.parametrize("k", range(4))
def test_tangential_rows_are_material_point_velocities(task, grasp, k):
    """G_T^T q_dot, J_T theta_dot: T-components of the coincident material points' velocities."""
    p = task.packed()
    for q, qd, th, thd in _states(task, grasp, seed=1):
        rec = _record(p, q, qd, th, thd, k)
        N = rec[[2, 3]]
        T = rec[[4, 5]]
        E = rec[[CF_EX, CF_EX + 1]]
        # object material point at E, link material point P = B + s u + r N
        c, s = np.cos(q[2]), np.sin(q[2])
        eb = np.array(
            [c * (E[0] - q[0]) + s * (E[1] - q[1]), -s * (E[0] - q[0]) + c * (E[1] - q[1])]
        )
        vo = (_object_point(q + H * qd, eb) - _object_point(q - H * qd, eb)) / (2 * H)
        bx, bz, alpha = link_frame(p, th, np.zeros(4), k)[:3]
        u = np.array([np.cos(alpha), np.sin(alpha)])
        P = np.array([bx, bz]) + rec[CF_S] * u + task.link_radius * N
        ca, sa = np.cos(alpha), np.sin(alpha)
        d = P - np.array([bx, bz])
        local = np.array([ca * d[0] + sa * d[1], -sa * d[0] + ca * d[1]])
        vl = (_link_point(p, th + H * thd, k, local) - _link_point(p, th - H * thd, k, local)) / (
            2 * H
        )
        assert rec[CF_GT : CF_GT + 3] @ qd == pytest.approx(T @ vo, abs=1e-7)
        assert rec[CF_JT : CF_JT + 4] @ thd == pytest.approx(T @ vl, abs=1e-7)
        assert rec[CF_GN : CF_GN + 3] @ qd == pytest.approx(N @ vo, abs=1e-7)
        assert rec[CF_JN : CF_JN + 4] @ thd == pytest.approx(N @ vl, abs=1e-7)
        assert rec[CF_VT] == pytest.approx(T @ (vo - vl), abs=1e-7)


@pytest.mark.parametrize("k", range(4))
def test_velocity_product_terms_match_finite_differences(task, grasp, k):
    """b = G_dot^T q_dot - J_dot theta_dot (eq. 20): derivative of the matrices along the motion."""
    p = task.packed()
    for q, qd, th, thd in _states(task, grasp, seed=2):
        rec = _record(p, q, qd, th, thd, k)
        plus = _record(p, q + H * qd, qd, th + H * thd, thd, k)
        minus = _record(p, q - H * qd, qd, th - H * thd, thd, k)
        for b, g, j in ((CF_BN, CF_GN, CF_JN), (CF_BT, CF_GT, CF_JT)):
            fd = (
                (plus[g : g + 3] - minus[g : g + 3]) @ qd
                - (plus[j : j + 4] - minus[j : j + 4]) @ thd
            ) / (2 * H)
            assert fd == pytest.approx(rec[b], abs=1e-6)


def test_hand_dynamics_match_lagrange_equations(task):
    """M_a from the kinetic energy, g_a = C(theta, theta_dot) theta_dot + dV/dtheta (eq. 2)."""
    p = task.packed()
    r = np.random.default_rng(3)
    for _ in range(5):
        th = r.uniform(-np.pi, np.pi, 4)
        thd = r.normal(0, 1, 4)
        Ma, ga = hand_dynamics(p, th, thd)
        assert np.allclose(Ma, Ma.T)
        assert np.all(np.linalg.eigvalsh(Ma) > 0)
        # kinetic energy 0.5 thd^T M thd: gradient wrt thd is M thd
        grad = np.array(
            [
                (hand_energy(p, th, thd + H * e)[0] - hand_energy(p, th, thd - H * e)[0]) / (2 * H)
                for e in np.eye(4)
            ]
        )
        assert np.allclose(grad, Ma @ thd, atol=1e-8)
        # Lagrange: g_a = M_dot thd - dT/dtheta + dV/dtheta
        Mdot = (hand_dynamics(p, th + H * thd, thd)[0] - hand_dynamics(p, th - H * thd, thd)[0]) / (
            2 * H
        )
        dT = np.array(
            [
                (hand_energy(p, th + H * e, thd)[0] - hand_energy(p, th - H * e, thd)[0]) / (2 * H)
                for e in np.eye(4)
            ]
        )
        dV = np.array(
            [
                (hand_energy(p, th + H * e, thd)[1] - hand_energy(p, th - H * e, thd)[1]) / (2 * H)
                for e in np.eye(4)
            ]
        )
        assert np.allclose(ga, Mdot @ thd - dT + dV, atol=1e-7)


def test_link_points_chain(task):
    p = task.packed()
    th = np.radians([120.0, -60.0, 50.0, 70.0])
    pts = link_points(p, th)
    assert np.allclose(pts[0, 0], task.finger_bases[0]) and np.allclose(
        pts[2, 0], task.finger_bases[1]
    )
    assert np.allclose(pts[0, 1], pts[1, 0]) and np.allclose(pts[2, 1], pts[3, 0])
    assert np.allclose(np.linalg.norm(pts[:, 1] - pts[:, 0], axis=1), task.link_length)
    assert np.degrees(np.arctan2(*(pts[1, 1] - pts[1, 0])[::-1])) == pytest.approx(60.0)


def test_point_ellipse_distance_against_dense_sampling():
    a, b = 0.185, 0.15
    psi = np.linspace(0, 2 * np.pi, 100001)
    ring = np.stack([a * np.cos(psi), b * np.sin(psi)], axis=1)
    r = np.random.default_rng(4)
    for _ in range(30):
        x, z = r.uniform(-0.4, 0.4, 2)
        d = point_ellipse_distance(a, b, x, z)
        ref = np.min(np.linalg.norm(ring - [x, z], axis=1))
        inside = (x / a) ** 2 + (z / b) ** 2 < 1
        assert d == pytest.approx(-ref if inside else ref, abs=2e-6)


def test_capsule_gap_accounts_for_link_ends(task):
    """The capsule distance is the segment's: the tangency on the axis line, or an end cap's."""
    p = task.packed()
    q = np.array([0.0, 0.30, 0.0])
    th = np.array([0.0, 0.0, np.pi, 0.0])  # both fingers flat along the palm, pointing inward
    psi = np.linspace(0, 2 * np.pi, 40001)
    a, b = task.semi_axes
    ring = q[:2] + np.stack([a * np.cos(psi), b * np.sin(psi)], axis=1)
    pts = link_points(p, th)
    for k in range(4):
        seg = pts[k, 0] + np.linspace(0, 1, 601)[:, None] * (pts[k, 1] - pts[k, 0])
        ref = min(np.min(np.linalg.norm(ring - x, axis=1)) for x in seg) - task.link_radius
        rec = _record(p, q, np.zeros(3), th, np.zeros(4), k)
        assert capsule_gap(p, q, th, k, rec) == pytest.approx(ref, abs=2e-4)
    # links 0 and 2 pass under the lowest point (0, 0.15): tangency on the segment
    rec = _record(p, q, np.zeros(3), th, np.zeros(4), 0)
    assert capsule_gap(p, q, th, 0, rec) == pytest.approx(0.15 - task.link_radius, abs=1e-9)
    # links 1 and 3 start at x = +-0.2 and point away: the end cap is closest, not the line
    rec = _record(p, q, np.zeros(3), th, np.zeros(4), 1)
    assert rec[CF_GAP] == pytest.approx(0.15 - task.link_radius, abs=1e-9)
    assert capsule_gap(p, q, th, 1, rec) > rec[CF_GAP] + 0.01
