"""Kinematics and dynamics of the two planar 2-link fingers (eq. 2).

Conventions are those of :mod:`wag_gym.task`: link ``k`` in 0..3 belongs to finger ``k // 2``;
``k % 2 == 0`` is the proximal link (its base is the finger's first joint on the palm), ``1`` the
distal link (its base is the knuckle). Joint 1 of a finger is the absolute angle of link 1, joint 2
is relative, so the absolute angle of the distal link is ``theta_j1 + theta_j2``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from wag_gym.task import P_BASE_X, P_BASE_Z, P_COM, P_GX, P_GZ, P_INERTIA, P_LEN, P_MASS

__all__ = ["link_frame", "hand_dynamics", "link_points", "hand_energy"]


@njit(cache=True, error_model="numpy")
def link_frame(p, theta, thetad, k):
    """Pose and velocity of link ``k``'s axis.

    Args:
        p: Packed task parameters (:meth:`TaskParams.packed`).
        theta: Joint angles, shape (4,).
        thetad: Joint velocities, shape (4,).
        k: Link index 0..3.

    Returns:
        ``(bx, bz, alpha, vbx, vbz, alphad, abx, abz, jbx, jbz)``: base point ``B`` of the link,
        absolute angle, base velocity, angular velocity, the base acceleration at zero joint
        acceleration (``J_B_dot theta_dot``) and the base Jacobian's only non-zero column
        ``dB/dtheta_j1`` (zero for a proximal link).
    """
    f = k // 2
    j1 = 2 * f
    ox = p[P_BASE_X + f]
    oz = p[P_BASE_Z + f]
    a1 = theta[j1]
    w1 = thetad[j1]
    if k % 2 == 0:
        return ox, oz, a1, 0.0, 0.0, w1, 0.0, 0.0, 0.0, 0.0
    l1 = p[P_LEN + k - 1]
    c1 = np.cos(a1)
    s1 = np.sin(a1)
    bx = ox + l1 * c1
    bz = oz + l1 * s1
    jbx = -l1 * s1
    jbz = l1 * c1
    return (
        bx,
        bz,
        a1 + theta[j1 + 1],
        jbx * w1,
        jbz * w1,
        w1 + thetad[j1 + 1],
        -l1 * w1 * w1 * c1,
        -l1 * w1 * w1 * s1,
        jbx,
        jbz,
    )


@njit(cache=True, error_model="numpy")
def link_points(p, theta):
    """End points of the four link axes, shape (4, 2, 2): ``[k, 0]`` base, ``[k, 1]`` tip."""
    out = np.empty((4, 2, 2))
    zero = np.zeros(4)
    for k in range(4):
        bx, bz, alpha = link_frame(p, theta, zero, k)[:3]
        L = p[P_LEN + k]
        out[k, 0, 0] = bx
        out[k, 0, 1] = bz
        out[k, 1, 0] = bx + L * np.cos(alpha)
        out[k, 1, 1] = bz + L * np.sin(alpha)
    return out


@njit(cache=True, error_model="numpy")
def hand_dynamics(p, theta, thetad):
    """Hand inertia matrix and bias torques of eq. 2: ``M_a theta_dd = tau - J^T f - g_a``.

    ``g_a`` holds the velocity-product (Coriolis and centripetal) torques and the gravity
    torques: ``g_a = sum_links m J_c^T (J_c_dot theta_dot - g)`` (Kane's equations; the link
    angular Jacobians are constant in the plane).

    Args:
        p: Packed task parameters.
        theta: Joint angles, shape (4,).
        thetad: Joint velocities, shape (4,).

    Returns:
        ``(M_a, g_a)`` of shapes (4, 4) and (4,). ``M_a`` is block diagonal (one 2x2 block per
        finger).
    """
    Ma = np.zeros((4, 4))
    ga = np.zeros(4)
    gx = p[P_GX]
    gz = p[P_GZ]
    for f in range(2):
        j1 = 2 * f
        j2 = j1 + 1
        l1 = p[P_LEN + j1]
        m1 = p[P_MASS + j1]
        m2 = p[P_MASS + j2]
        i1 = p[P_INERTIA + j1]
        i2 = p[P_INERTIA + j2]
        c1 = p[P_COM + j1]
        c2 = p[P_COM + j2]
        a1 = theta[j1]
        a2 = a1 + theta[j2]
        w1 = thetad[j1]
        w2 = w1 + thetad[j2]
        ca1, sa1 = np.cos(a1), np.sin(a1)
        ca2, sa2 = np.cos(a2), np.sin(a2)
        cos2 = np.cos(theta[j2])
        Ma[j1, j1] = i1 + i2 + m1 * c1 * c1 + m2 * (l1 * l1 + c2 * c2 + 2 * l1 * c2 * cos2)
        Ma[j1, j2] = i2 + m2 * (c2 * c2 + l1 * c2 * cos2)
        Ma[j2, j1] = Ma[j1, j2]
        Ma[j2, j2] = i2 + m2 * c2 * c2
        # link 1 centre of mass: Jc = [c1 w(a1), 0]; bias acceleration -c1 w1^2 u(a1)
        e1x = -c1 * w1 * w1 * ca1 - gx
        e1z = -c1 * w1 * w1 * sa1 - gz
        ga[j1] += m1 * (-c1 * sa1 * e1x + c1 * ca1 * e1z)
        # link 2 centre of mass: Jc = [l1 w(a1) + c2 w(a2), c2 w(a2)]
        e2x = -l1 * w1 * w1 * ca1 - c2 * w2 * w2 * ca2 - gx
        e2z = -l1 * w1 * w1 * sa1 - c2 * w2 * w2 * sa2 - gz
        d2 = -c2 * sa2 * e2x + c2 * ca2 * e2z
        ga[j1] += m2 * (-l1 * sa1 * e2x + l1 * ca1 * e2z + d2)
        ga[j2] += m2 * d2
    return Ma, ga


@njit(cache=True, error_model="numpy")
def hand_energy(p, theta, thetad):
    """Kinetic and potential energy of the fingers, ``(T, V)`` with ``V = -sum m g . p_c``."""
    Ma, _ = hand_dynamics(p, theta, np.zeros(4))
    T = 0.5 * thetad @ (Ma @ thetad)
    V = 0.0
    for f in range(2):
        j1 = 2 * f
        ox = p[P_BASE_X + f]
        oz = p[P_BASE_Z + f]
        a1 = theta[j1]
        a2 = a1 + theta[j1 + 1]
        l1 = p[P_LEN + j1]
        c1 = p[P_COM + j1]
        c2 = p[P_COM + j1 + 1]
        p1x, p1z = ox + c1 * np.cos(a1), oz + c1 * np.sin(a1)
        p2x = ox + l1 * np.cos(a1) + c2 * np.cos(a2)
        p2z = oz + l1 * np.sin(a1) + c2 * np.sin(a2)
        V -= p[P_MASS + j1] * (p[P_GX] * p1x + p[P_GZ] * p1z)
        V -= p[P_MASS + j1 + 1] * (p[P_GX] * p2x + p[P_GZ] * p2z)
    return T, V
