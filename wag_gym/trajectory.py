"""Object trajectories: the nominal straight line and the rest-to-rest segments (eq. 29-30).

The nominal trajectory ``q~(t)`` is the straight line from ``q_start`` to ``q_goal`` over
``[0, t_goal]`` (docs/modeling.md §6). A segment on ``[t_j, t_j+1]`` starts and ends on
it (eq. 29) and at rest (eq. 30). Its shape is the quintic ``sigma(u) = 10 u^3 - 15 u^4 + 6 u^5``
of the normalised time ``u = (t - t_j) / (t_j+1 - t_j)``, the lowest-order polynomial with zero
velocity *and* zero acceleration at both ends, so that the object is at rest with no jump in the
joint torques at a switch:

    q(t) = q~(t_j) + (q~(t_j+1) - q~(t_j)) sigma(u).

Switching on the move (beyond eq. 30, docs/modeling.md §6): a segment may instead start and
end with given object velocities ``v_a``, ``v_b`` (and zero acceleration), the quintic Hermite

    q(t) = q_a + (q_b - q_a) sigma(u) + T (v_a h_a(u) + v_b h_b(u)),
    h_a(u) = u - 6 u^3 + 8 u^4 - 3 u^5,    h_b(u) = -4 u^3 + 7 u^4 - 3 u^5,

with ``T = t_j+1 - t_j``; ``h_a`` has unit slope at ``u = 0`` and ``h_b`` at ``u = 1``, both
with zero value, zero slope at the other end and zero curvature at both ends. With
``v_a = v_b = 0`` it is the rest-to-rest quintic, evaluated by the same arithmetic
(:func:`segment_state`). :func:`switch_velocities` gives the usual choice: the nominal straight
line's velocity at interior switches, zero at ``t = 0`` and ``t_goal``.

Starting from a measured state (the closed loop, docs/modeling.md §6): the object is where the
world put it, moving and accelerating, and rejoins the segment's end pose ``q_b`` (velocity
``v_b``, zero acceleration) at ``t_j+1``. Six conditions, position, velocity and acceleration at
both ends, make the quintic the lowest-order polynomial that meets them; the measured
acceleration ``a_a`` adds the third Hermite basis function

    q(t) += T^2 a_a g_a(u),    g_a(u) = u^2 (1 - u)^3 / 2 = u^2/2 - 3 u^3/2 + 3 u^4/2 - u^5/2,

with zero value and slope and unit curvature at ``u = 0`` (so ``q_ddot(t_j) = a_a``) and zero
value, slope and curvature at ``u = 1`` (:func:`segment_state_measured`; with ``a_a = 0`` it
is :func:`segment_state_bc`, bit for bit).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "nominal_pose",
    "nominal_velocity",
    "segment_state",
    "segment_state_bc",
    "segment_state_measured",
    "switch_velocities",
]


def nominal_pose(q_start, q_goal, t_goal: float, t: float) -> np.ndarray:
    """Pose on the nominal straight-line trajectory at time ``t`` (clipped to [0, t_goal])."""
    u = min(max(t / t_goal, 0.0), 1.0)
    q_start = np.asarray(q_start, dtype=float)
    return q_start + (np.asarray(q_goal, dtype=float) - q_start) * u


def nominal_velocity(q_start, q_goal, t_goal: float) -> np.ndarray:
    """Velocity of the nominal straight line, ``(q_goal - q_start) / t_goal``."""
    return (np.asarray(q_goal, dtype=float) - np.asarray(q_start, dtype=float)) / t_goal


def switch_velocities(q_start, q_goal, t_goal: float, t_a: float, t_b: float):
    """Boundary velocities of a segment ``[t_a, t_b]`` that switches on the move.

    The nominal line's velocity at an interior switch, zero at ``t = 0`` and at ``t_goal``
    (the task starts and ends at rest).

    Returns:
        ``(v_a, v_b)``, each of shape (3,).
    """
    v = nominal_velocity(q_start, q_goal, t_goal)
    eps = 1e-12 * max(1.0, t_goal)
    v_a = np.zeros(3) if t_a <= eps else v
    v_b = np.zeros(3) if t_b >= t_goal - eps else v.copy()
    return v_a, v_b


@njit(cache=True, error_model="numpy")
def segment_state(q_a, q_b, t_a, t_b, t):
    """Pose, velocity and acceleration on the rest-to-rest segment from ``q_a`` to ``q_b``.

    Args:
        q_a: Pose at ``t_a`` (on the nominal trajectory, eq. 29).
        q_b: Pose at ``t_b``.
        t_a: Segment start time.
        t_b: Segment end time (> ``t_a``).
        t: Query time; clipped to ``[t_a, t_b]``.

    Returns:
        ``(q, q_dot, q_ddot)``, each of shape (3,).
    """
    T = t_b - t_a
    u = min(max((t - t_a) / T, 0.0), 1.0)
    u2 = u * u
    u3 = u2 * u
    s = u3 * (10.0 - 15.0 * u + 6.0 * u2)
    sd = 30.0 * u2 * (1.0 - u) * (1.0 - u) / T
    sdd = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (T * T)
    q = np.empty(3)
    qd = np.empty(3)
    qdd = np.empty(3)
    for i in range(3):
        dq = q_b[i] - q_a[i]
        q[i] = q_a[i] + dq * s
        qd[i] = dq * sd
        qdd[i] = dq * sdd
    return q, qd, qdd


@njit(cache=True, error_model="numpy")
def segment_state_bc(q_a, q_b, v_a, v_b, t_a, t_b, t):
    """Pose, velocity and acceleration on the segment with end velocities ``v_a``, ``v_b``.

    The quintic Hermite of the module docstring (zero acceleration at both ends); with
    ``v_a = v_b = 0`` exactly :func:`segment_state` (same arithmetic, bit for bit).

    Args:
        q_a, q_b: Poses at ``t_a`` and ``t_b``.
        v_a, v_b: Object velocities at ``t_a`` and ``t_b``.
        t_a, t_b: Segment start and end (``t_b > t_a``).
        t: Query time; clipped to ``[t_a, t_b]``.

    Returns:
        ``(q, q_dot, q_ddot)``, each of shape (3,).
    """
    rest = True
    for i in range(3):
        if v_a[i] != 0.0 or v_b[i] != 0.0:
            rest = False
    if rest:
        return segment_state(q_a, q_b, t_a, t_b, t)
    q, qd, qdd = segment_state(q_a, q_b, t_a, t_b, t)
    T = t_b - t_a
    u = min(max((t - t_a) / T, 0.0), 1.0)
    u2 = u * u
    u3 = u2 * u
    u4 = u3 * u
    ha = u - 6.0 * u3 + 8.0 * u4 - 3.0 * u4 * u
    hb = -4.0 * u3 + 7.0 * u4 - 3.0 * u4 * u
    hda = 1.0 - 18.0 * u2 + 32.0 * u3 - 15.0 * u4
    hdb = -12.0 * u2 + 28.0 * u3 - 15.0 * u4
    hdda = -36.0 * u + 96.0 * u2 - 60.0 * u3
    hddb = -24.0 * u + 84.0 * u2 - 60.0 * u3
    for i in range(3):
        q[i] += T * (v_a[i] * ha + v_b[i] * hb)
        qd[i] += v_a[i] * hda + v_b[i] * hdb
        qdd[i] += (v_a[i] * hdda + v_b[i] * hddb) / T
    return q, qd, qdd


@njit(cache=True, error_model="numpy")
def segment_state_measured(q_a, q_b, v_a, v_b, a_a, t_a, t_b, t):
    """Pose, velocity and acceleration on the segment that starts from a measured state.

    The quintic of the module docstring: ``q_a``, ``v_a`` and the acceleration ``a_a`` at
    ``t_a`` (a measured state, docs/modeling.md §6), ``q_b``, ``v_b`` and zero acceleration at
    ``t_b``: :func:`segment_state_bc` plus ``T^2 a_a g_a(u)``. With ``a_a = 0`` it returns
    :func:`segment_state_bc` itself (the rest-to-rest segments of eq. 29-30 and the switches
    on the move, bit for bit).

    Args:
        q_a, q_b: Poses at ``t_a`` and ``t_b``.
        v_a, v_b: Object velocities at ``t_a`` and ``t_b``.
        a_a: Object acceleration at ``t_a``.
        t_a, t_b: Segment start and end (``t_b > t_a``).
        t: Query time; clipped to ``[t_a, t_b]``.

    Returns:
        ``(q, q_dot, q_ddot)``, each of shape (3,).
    """
    q, qd, qdd = segment_state_bc(q_a, q_b, v_a, v_b, t_a, t_b, t)
    if a_a[0] == 0.0 and a_a[1] == 0.0 and a_a[2] == 0.0:
        return q, qd, qdd
    T = t_b - t_a
    u = min(max((t - t_a) / T, 0.0), 1.0)
    u2 = u * u
    u3 = u2 * u
    u4 = u3 * u
    g = 0.5 * u2 - 1.5 * u3 + 1.5 * u4 - 0.5 * u4 * u
    gd = u - 4.5 * u2 + 6.0 * u3 - 2.5 * u4
    gdd = 1.0 - 9.0 * u + 18.0 * u2 - 10.0 * u3
    for i in range(3):
        q[i] += T * T * a_a[i] * g
        qd[i] += T * a_a[i] * gd
        qdd[i] += a_a[i] * gdd
    return q, qd, qdd
