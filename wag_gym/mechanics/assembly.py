"""Mode matrices: stacking the per-contact rows into the paper's G_A, J_A, G_Amu, J_Amu, B_mu, A.

For a mode with ``n_S`` sliding and ``n_R`` rolling contacts the planar force vector is (eq. 7)

    f_A = [f_NS (n_S), f_NR (n_R), f_TR (n_R)],   m = n_S + 2 n_R entries,

sliding and rolling contacts each in link order. The rows of ``J_A`` and columns of ``G_A``
follow the same order (eq. 18); the sliding substitution ``f_TS = U_TS f_NS`` with
``U_TS = -mu sign(v_TS)`` (eq. 9-11, planar) gives ``G_Amu``, ``J_Amu`` (eq. 12-13).

The friction coefficient ``mu`` is a scalar (every contact) or one per link, shape (4,)
(``TaskParams.link_friction``; docs/modeling.md §4): each contact then uses its own link's
value, in ``U_TS`` and in the pyramid rows of ``B_mu``. Both forms go through ``np.ones(n) *
mu``, which is ``mu`` exactly, so a scalar and four equal values give the same matrices bit for
bit.

``B_mu`` (eq. 7) is used with ``U_R = diag(+mu)``: the printed ``diag(-mu)`` would demand
``f_T >= mu f_N`` and ``f_T <= -mu f_N`` at once; the intended constraint is eq. 4-6. The rows
``f_NR >= 0`` of eq. 6 are included explicitly (they are implied by the pyramid rows only for
``mu > 0``). So ``B_mu`` has ``n_S + 3 n_R`` rows.

``A`` is the LCP matrix of eq. 21: ``A = [G_A^T, -J_A] M^-1 [G_Amu^T, -J_Amu]^T``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from wag_gym.mechanics.contact import CF_BN, CF_BT, CF_GAP, CF_GN, CF_GT, CF_JN, CF_JT, CF_VN, CF_VT
from wag_gym.modes import ROLL, SLIDE

__all__ = [
    "row_layout",
    "constraint_rows",
    "sliding_substitution",
    "assemble",
    "friction_matrix",
    "mode_friction_matrix",
    "lcp_matrix",
]


@njit(cache=True, error_model="numpy")
def row_layout(codes):
    """Row layout of ``f_A`` for a mode.

    Returns:
        ``(links, kinds, n_s, n_r)``: for every row of ``f_A``, the link it belongs to and its
        kind (0 normal, 1 tangential).
    """
    n_s = 0
    n_r = 0
    for k in range(4):
        if codes[k] == SLIDE:
            n_s += 1
        elif codes[k] == ROLL:
            n_r += 1
    m = n_s + 2 * n_r
    links = np.empty(m, dtype=np.int64)
    kinds = np.zeros(m, dtype=np.int64)
    i = 0
    for k in range(4):
        if codes[k] == SLIDE:
            links[i] = k
            i += 1
    for k in range(4):
        if codes[k] == ROLL:
            links[i] = k
            links[i + n_r] = k
            kinds[i + n_r] = 1
            i += 1
    return links, kinds, n_s, n_r


@njit(cache=True, error_model="numpy")
def constraint_rows(codes, C):
    """``G_A``, ``J_A`` (eq. 18) and per row the terms of eq. 20: see :func:`assemble`."""
    links, kinds, n_s, n_r = row_layout(codes)
    m = links.shape[0]
    GA = np.zeros((3, m))
    JA = np.zeros((m, 4))
    bias = np.zeros(m)
    vel = np.zeros(m)
    gap = np.zeros(m)
    for i in range(m):
        k = links[i]
        g0 = CF_GN if kinds[i] == 0 else CF_GT
        j0 = CF_JN if kinds[i] == 0 else CF_JT
        for r in range(3):
            GA[r, i] = C[k, g0 + r]
        for c in range(4):
            JA[i, c] = C[k, j0 + c]
        if kinds[i] == 0:
            bias[i] = C[k, CF_BN]
            vel[i] = C[k, CF_VN]
            gap[i] = C[k, CF_GAP]
        else:
            bias[i] = C[k, CF_BT]
            vel[i] = C[k, CF_VT]
    return GA, JA, bias, vel, gap


@njit(cache=True, error_model="numpy")
def sliding_substitution(codes, C, slip, mu, GA, JA):
    """``G_Amu``, ``J_Amu`` of eq. 12-13: sliding columns ``G_NS + G_TS U_TS`` (eq. 9-11).

    ``U_TS = -mu_k sign(v_TS)`` with ``mu_k`` the sliding link's coefficient (``mu``: a scalar
    or per link, shape (4,)).
    """
    mu_link = np.ones(4) * mu
    GAmu = GA.copy()
    JAmu = JA.copy()
    i = 0
    for k in range(4):
        if codes[k] != SLIDE:
            continue
        u = -mu_link[k] * slip[k]
        for r in range(3):
            GAmu[r, i] += u * C[k, CF_GT + r]
        for c in range(4):
            JAmu[i, c] += u * C[k, CF_JT + c]
        i += 1
    return GAmu, JAmu


@njit(cache=True, error_model="numpy")
def assemble(codes, C, slip, mu):
    """Stack the contact records of the links in contact into the mode matrices.

    Args:
        codes: Mode codes per link (0 none, 1 rolling, 2 sliding).
        C: Contact records, shape (4, N_FIELDS) (:func:`contact_kinematics`).
        slip: Sliding direction per link (+-1), used for sliding links only (eq. 10).
        mu: Friction coefficient, a scalar (every link) or per link, shape (4,).

    Returns:
        ``(G_A, J_A, G_Amu, J_Amu, bias, vel, gap)``: matrices of shapes (3, m), (m, 4), (3, m),
        (m, 4); and per row the velocity-product term of eq. 20, the relative velocity (eq. 18,
        zero on the constraint manifold) and, for normal rows, the gap (0 on tangential rows).
    """
    GA, JA, bias, vel, gap = constraint_rows(codes, C)
    GAmu, JAmu = sliding_substitution(codes, C, slip, mu, GA, JA)
    return GA, JA, GAmu, JAmu, bias, vel, gap


@njit(cache=True, error_model="numpy")
def friction_matrix(n_s, n_r, mu):
    """``B_mu`` of eq. 7 (with the sign of ``U_R`` corrected and eq. 6 rows for rolling normals).

    Args:
        n_s: Number of sliding contacts.
        n_r: Number of rolling contacts.
        mu: Friction coefficient, a scalar (every rolling contact) or one per rolling contact,
            shape (n_r,), in the order of ``f_A`` (link order; :func:`mode_friction_matrix`
            picks them from per-link coefficients).

    Returns:
        Matrix of shape (n_s + 3 n_r, n_s + 2 n_r); ``B_mu f_A >= 0`` is eq. 4-6.
    """
    mu_r = np.ones(n_r) * mu
    m = n_s + 2 * n_r
    B = np.zeros((n_s + 3 * n_r, m))
    for i in range(n_s):
        B[i, i] = 1.0
    for j in range(n_r):
        iN = n_s + j
        iT = n_s + n_r + j
        B[n_s + j, iN] = 1.0  # f_N >= 0 (eq. 6)
        B[n_s + n_r + j, iN] = mu_r[j]  # mu f_N + f_T >= 0 (eq. 4)
        B[n_s + n_r + j, iT] = 1.0
        B[n_s + 2 * n_r + j, iN] = mu_r[j]  # mu f_N - f_T >= 0 (eq. 4)
        B[n_s + 2 * n_r + j, iT] = -1.0
    return B


@njit(cache=True, error_model="numpy")
def mode_friction_matrix(codes, mu):
    """``B_mu`` of eq. 7 for a mode, each rolling contact's pyramid (eq. 4-5) with its own link's
    coefficient.

    Args:
        codes: Mode codes per link (0 none, 1 rolling, 2 sliding).
        mu: Friction coefficient, a scalar (every link) or per link, shape (4,).

    Returns:
        :func:`friction_matrix` of the mode.
    """
    links, _, n_s, n_r = row_layout(codes)
    mu_link = np.ones(4) * mu
    mu_r = np.empty(n_r)
    for j in range(n_r):
        mu_r[j] = mu_link[links[n_s + j]]
    return friction_matrix(n_s, n_r, mu_r)


@njit(cache=True, error_model="numpy")
def lcp_matrix(GA, JA, GAmu, JAmu, Mo_diag, Ma):
    """LCP matrix of eq. 21, ``A = G_A^T Mo^-1 G_Amu + J_A Ma^-1 J_Amu^T``.

    ``Ma`` is block diagonal with one 2x2 block per finger, inverted in closed form.
    """
    Mainv = np.zeros((4, 4))
    for f in range(2):
        i = 2 * f
        a, b, c, d = Ma[i, i], Ma[i, i + 1], Ma[i + 1, i], Ma[i + 1, i + 1]
        det = a * d - b * c
        Mainv[i, i] = d / det
        Mainv[i, i + 1] = -b / det
        Mainv[i + 1, i] = -c / det
        Mainv[i + 1, i + 1] = a / det
    m = GA.shape[1]
    A = np.zeros((m, m))
    for i in range(m):
        for j in range(m):
            s = 0.0
            for r in range(3):
                s += GA[r, i] * GAmu[r, j] / Mo_diag[r]
            A[i, j] = s
    for i in range(m):
        for j in range(m):
            s = 0.0
            for a in range(4):
                for b in range(4):
                    s += JA[i, a] * Mainv[a, b] * JAmu[j, b]
            A[i, j] += s
    return A
