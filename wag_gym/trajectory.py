"""Object trajectories: the nominal straight line and the rest-to-rest segments (eq. 29-30).

The nominal trajectory ``q~(t)`` is the straight line from ``q_start`` to ``q_goal`` over
``[0, t_goal]`` (docs/modeling.md, section 6). A segment on ``[t_j, t_j+1]`` starts and ends on
it (eq. 29) and at rest (eq. 30). Its shape is the quintic ``sigma(u) = 10 u^3 - 15 u^4 + 6 u^5``
of the normalised time ``u = (t - t_j) / (t_j+1 - t_j)``, the lowest-order polynomial with zero
velocity *and* zero acceleration at both ends, so that the object is at rest with no jump in the
joint torques at a switch:

    q(t) = q~(t_j) + (q~(t_j+1) - q~(t_j)) sigma(u).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["nominal_pose", "segment_state"]


def nominal_pose(q_start, q_goal, t_goal: float, t: float) -> np.ndarray:
    """Pose on the nominal straight-line trajectory at time ``t`` (clipped to [0, t_goal])."""
    u = min(max(t / t_goal, 0.0), 1.0)
    q_start = np.asarray(q_start, dtype=float)
    return q_start + (np.asarray(q_goal, dtype=float) - q_start) * u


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
