"""Contact geometry and contact kinematics between a link capsule and the ellipse (eq. 15-20).

Every link, proximal or distal, is a capsule: a segment (the link axis) of length ``L`` swept by
a disc of radius ``r``. A flat link touches the convex ellipse where the ellipse's outward
normal is perpendicular to the link, so for a link at absolute angle ``alpha`` with axis direction
``u = (cos alpha, sin alpha)`` and axis normal ``w = (-sin alpha, cos alpha)``:

* ``n = sigma w`` is the ellipse's outward normal at the contact (``sigma = +-1``: the side of the
  link the object is on), ``N = -n`` the paper's *inward* normal (pointing into the object) and
  ``T = perp(N) = sigma u`` the tangent (``perp`` rotates by +90 deg);
* ``E`` is the support point of the ellipse in direction ``n`` (the contact point on the object),
  ``s = (E - B) . u`` the position of the contact along the link (``B`` the link's base joint),
  ``gap = (E - B) . N - r`` the signed distance between the surfaces;
* the link's material point at the contact is ``P = B + s u + r N``.

Force sign convention: ``f_N >= 0`` and ``f_T`` act on the object along ``N`` and ``T``; the
link receives the opposite. Columns of ``G`` are object wrenches ``(F_x, F_z, M)`` about the
object's centre, rows of ``J`` map joint velocities to the link point's velocity along ``N``/``T``.
The relative velocity (eq. 15) is ``v = G^T q_dot - J theta_dot``; ``v_N = d gap / dt``.
The velocity-product terms of eq. 20, ``b = G_dot^T q_dot - J_dot theta_dot``, are computed in
closed form (the contact point migrates over both surfaces); tests check them against finite
differences.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from wag_gym.mechanics.hand import link_frame
from wag_gym.task import P_A, P_B, P_LEN, P_R

__all__ = [
    "contact_kinematics",
    "contact_records",
    "capsule_gap",
    "point_ellipse_distance",
    "N_FIELDS",
    "CF_EX",
    "CF_EZ",
    "CF_NX",
    "CF_NZ",
    "CF_TX",
    "CF_TZ",
    "CF_S",
    "CF_GAP",
    "CF_SIGMA",
    "CF_BETA",
    "CF_GN",
    "CF_GT",
    "CF_JN",
    "CF_JT",
    "CF_VN",
    "CF_VT",
    "CF_BN",
    "CF_BT",
    "CF_SD",
]

# Fields of a contact record (one row of a (4, N_FIELDS) array, one row per link).
CF_EX, CF_EZ = 0, 1  # contact point on the ellipse, hand frame
CF_NX, CF_NZ = 2, 3  # inward normal N
CF_TX, CF_TZ = 4, 5  # tangent T = perp(N)
CF_S = 6  # position of the contact along the link axis from its base joint [m]
CF_GAP = 7  # signed surface distance [m]
CF_SIGMA = 8  # side of the link the object is on (+-1)
CF_BETA = 9  # angle of the outward normal in the object's body frame (position on the ellipse)
CF_GN = 10  # 3 entries: column of G_N
CF_GT = 13  # 3 entries: column of G_T
CF_JN = 16  # 4 entries: row of J_N
CF_JT = 20  # 4 entries: row of J_T
CF_VN, CF_VT = 24, 25  # relative velocity along N and T (eq. 15)
CF_BN, CF_BT = 26, 27  # velocity-product terms G_dot^T q_dot - J_dot theta_dot (eq. 20)
CF_SD = 28  # rate of the contact position along the link, d s / dt [m/s], at (q_dot, theta_dot)
N_FIELDS = 29


@njit(cache=True, error_model="numpy")
def _cross(ax, az, bx, bz):
    return ax * bz - az * bx


@njit(cache=True, error_model="numpy")
def contact_kinematics(p, q, qd, theta, thetad, k, out):
    """Contact frame, matrices, relative velocity and velocity-product terms for link ``k``.

    Args:
        p: Packed task parameters.
        q: Object pose ``(x, z, phi)``.
        qd: Object velocity.
        theta: Joint angles, shape (4,).
        thetad: Joint velocities, shape (4,).
        k: Link index 0..3.
        out: Contact record to fill, shape (N_FIELDS,) (see the ``CF_*`` fields).
    """
    bx, bz, alpha, vbx, vbz, alphad, abx, abz, jbx, jbz = link_frame(p, theta, thetad, k)
    distal = k % 2 == 1
    j1 = 2 * (k // 2)
    ux, uz = np.cos(alpha), np.sin(alpha)
    wx, wz = -uz, ux
    cx, cz, phi = q[0], q[1], q[2]
    sigma = 1.0 if (bx - cx) * wx + (bz - cz) * wz >= 0.0 else -1.0
    nx, nz = sigma * wx, sigma * wz
    Nx, Nz = -nx, -nz
    Tx, Tz = -Nz, Nx
    cp, sp = np.cos(phi), np.sin(phi)
    beta = np.arctan2(-sp * nx + cp * nz, cp * nx + sp * nz)
    cb, sb = np.cos(beta), np.sin(beta)
    a2 = p[P_A] * p[P_A]
    b2 = p[P_B] * p[P_B]
    h = np.sqrt(a2 * cb * cb + b2 * sb * sb)
    sbx, sbz = a2 * cb / h, b2 * sb / h
    dh = (b2 - a2) * sb * cb / h
    dsbx = (-a2 * sb * h - a2 * cb * dh) / (h * h)
    dsbz = (b2 * cb * h - b2 * sb * dh) / (h * h)
    rx, rz = cp * sbx - sp * sbz, sp * sbx + cp * sbz  # E - c
    ex, ez = cx + rx, cz + rz
    s = (ex - bx) * ux + (ez - bz) * uz
    rad = p[P_R]
    gap = (ex - bx) * Nx + (ez - bz) * Nz - rad
    pbx, pbz = s * ux + rad * Nx, s * uz + rad * Nz  # P - B

    out[:] = 0.0
    out[CF_EX], out[CF_EZ] = ex, ez
    out[CF_NX], out[CF_NZ] = Nx, Nz
    out[CF_TX], out[CF_TZ] = Tx, Tz
    out[CF_S], out[CF_GAP], out[CF_SIGMA], out[CF_BETA] = s, gap, sigma, beta
    out[CF_GN], out[CF_GN + 1], out[CF_GN + 2] = Nx, Nz, _cross(rx, rz, Nx, Nz)
    out[CF_GT], out[CF_GT + 1], out[CF_GT + 2] = Tx, Tz, _cross(rx, rz, Tx, Tz)
    cpn = _cross(pbx, pbz, Nx, Nz)
    cpt = _cross(pbx, pbz, Tx, Tz)
    if distal:
        out[CF_JN + j1] = Nx * jbx + Nz * jbz + cpn
        out[CF_JN + j1 + 1] = cpn
        out[CF_JT + j1] = Tx * jbx + Tz * jbz + cpt
        out[CF_JT + j1 + 1] = cpt
    else:
        out[CF_JN + j1] = cpn
        out[CF_JT + j1] = cpt

    # relative velocity of the coincident material points (eq. 15)
    vox, voz = qd[0] - qd[2] * rz, qd[1] + qd[2] * rx
    vlx, vlz = vbx - alphad * pbz, vbz + alphad * pbx
    out[CF_VN] = Nx * (vox - vlx) + Nz * (voz - vlz)
    out[CF_VT] = Tx * (vox - vlx) + Tz * (voz - vlz)

    # configuration rates along (q_dot, theta_dot)
    betad = alphad - qd[2]
    ndx, ndz = alphad * Tx, alphad * Tz  # N_dot
    tdx, tdz = -alphad * Nx, -alphad * Nz  # T_dot
    rdx = -qd[2] * rz + (cp * dsbx - sp * dsbz) * betad
    rdz = qd[2] * rx + (sp * dsbx + cp * dsbz) * betad
    edx, edz = qd[0] + rdx, qd[1] + rdz
    sd = (edx - vbx) * ux + (edz - vbz) * uz + alphad * ((ex - bx) * wx + (ez - bz) * wz)
    pbdx = sd * ux - s * alphad * uz + rad * ndx
    pbdz = sd * uz + s * alphad * ux + rad * ndz
    # b = d/dt(G^T) q_dot - d/dt(J) theta_dot at fixed velocities (eq. 20)
    gn = ndx * qd[0] + ndz * qd[1] + (_cross(rdx, rdz, Nx, Nz) + _cross(rx, rz, ndx, ndz)) * qd[2]
    jn = (
        ndx * vbx
        + ndz * vbz
        + Nx * abx
        + Nz * abz
        + (_cross(pbdx, pbdz, Nx, Nz) + _cross(pbx, pbz, ndx, ndz)) * alphad
    )
    gt = tdx * qd[0] + tdz * qd[1] + (_cross(rdx, rdz, Tx, Tz) + _cross(rx, rz, tdx, tdz)) * qd[2]
    jt = (
        tdx * vbx
        + tdz * vbz
        + Tx * abx
        + Tz * abz
        + (_cross(pbdx, pbdz, Tx, Tz) + _cross(pbx, pbz, tdx, tdz)) * alphad
    )
    out[CF_BN] = gn - jn
    out[CF_BT] = gt - jt
    out[CF_SD] = sd


@njit(cache=True, error_model="numpy")
def contact_records(p, q, qd, theta, thetad):
    """:func:`contact_kinematics` of all four links at one state, shape (4, N_FIELDS)."""
    C = np.zeros((4, N_FIELDS))
    for k in range(4):
        contact_kinematics(p, q, qd, theta, thetad, k, C[k])
    return C


@njit(cache=True, error_model="numpy")
def point_ellipse_distance(a, b, x, z):
    """Signed distance from the point ``(x, z)`` (body frame) to the ellipse ``(a, b)``.

    Negative inside. The closest point is ``x_i = a_i^2 y_i / (t + a_i^2)`` where ``t`` is the root
    of the secular equation ``F(t) = sum (a_i y_i / (t + a_i^2))^2 - 1``. Outside the ellipse ``F``
    is convex and decreasing on ``t >= 0`` with ``F(0) > 0``, so Newton's method from ``t = 0``
    converges monotonically; inside, bisection on ``(-min a_i^2, 0)``.
    """
    x = abs(x)
    z = abs(z)
    a2, b2 = a * a, b * b
    f0 = x * x / a2 + z * z / b2 - 1.0
    if f0 == 0.0:
        return 0.0
    if f0 > 0.0:
        t = 0.0
        for _ in range(100):
            px = a * x / (t + a2)
            pz = b * z / (t + b2)
            F = px * px + pz * pz - 1.0
            dF = -2.0 * (px * px / (t + a2) + pz * pz / (t + b2))
            step = F / dF
            t -= step
            if abs(step) <= 1e-15 * max(1.0, t) or F <= 0.0:
                break
    else:
        lo, hi = -min(a2, b2), 0.0
        for _ in range(200):
            t = 0.5 * (lo + hi)
            F = (a * x / (t + a2)) ** 2 + (b * z / (t + b2)) ** 2 - 1.0
            if F > 0.0:
                lo = t
            else:
                hi = t
            if hi - lo <= 1e-16:
                break
        t = 0.5 * (lo + hi)
    ex = a2 * x / (t + a2)
    ez = b2 * z / (t + b2)
    d = np.sqrt((x - ex) ** 2 + (z - ez) ** 2)
    return d if f0 > 0.0 else -d


@njit(cache=True, error_model="numpy")
def capsule_gap(p, q, theta, k, rec):
    """Signed distance between the capsule of link ``k`` and the ellipse (the whole segment).

    Unlike ``rec[CF_GAP]`` (tangency on the infinite axis line), this accounts for the link's
    finite length: where the tangency point lies beyond an end of the axis, the distance is the
    end cap's. ``rec`` must hold :func:`contact_kinematics` for the same configuration.
    """
    L = p[P_LEN + k]
    s = rec[CF_S]
    bx, bz, alpha = link_frame(p, theta, np.zeros(4), k)[:3]
    ux, uz = np.cos(alpha), np.sin(alpha)
    cp, sp = np.cos(q[2]), np.sin(q[2])
    a, b = p[P_A], p[P_B]
    # does the axis segment cross the ellipse? (quadratic in the body frame)
    px, pz = bx - q[0], bz - q[1]
    p0x, p0z = cp * px + sp * pz, -sp * px + cp * pz
    dx, dz = cp * ux + sp * uz, -sp * ux + cp * uz
    qa = (dx / a) ** 2 + (dz / b) ** 2
    qb = 2.0 * (p0x * dx / (a * a) + p0z * dz / (b * b))
    qc = (p0x / a) ** 2 + (p0z / b) ** 2 - 1.0
    disc = qb * qb - 4.0 * qa * qc
    if disc > 0.0:
        sq = np.sqrt(disc)
        t1 = (-qb - sq) / (2.0 * qa)
        t2 = (-qb + sq) / (2.0 * qa)
        if t2 >= 0.0 and t1 <= L:
            return rec[CF_GAP]  # the axis itself enters the ellipse: penetration depth
    elif 0.0 <= s <= L:
        return rec[CF_GAP]  # the axis misses the ellipse and the tangency lies on the segment
    d0 = point_ellipse_distance(a, b, p0x, p0z)
    d1 = point_ellipse_distance(a, b, p0x + L * dx, p0z + L * dz)
    return min(d0, d1) - p[P_R]
