"""A straightforward numpy + qpsolvers evaluation of the inverse problem: the kernel's oracle.

It solves the same problem as :func:`wag_gym.mechanics.kernel.segment_kernel` with different
numerics wherever the kernel has a fast path: ``numpy.linalg.pinv`` for eq. 33 instead of the
normal equations, singular values from ``numpy.linalg.svd`` and principal minors from
``numpy.linalg.det`` for (24)-(28), the force QP of eq. 32 through qpsolvers instead of the closed
form, and a Python RK4 loop. The contact geometry, the mode matrices and the policy rules (sliding
direction, touch rule) are the shared kernels, so a disagreement points at the fast numerics.
It is about 20 times slower (``python -m experiments.speed.inverse``) and is used by the tests
and the benchmark only. Under the "join" event rule it stops at the first contact event (the tests
compare the two paths on plans without events; joins are tested on the compiled path); with
``stop_on_event`` it ends the segment at the touch like the kernel. The null-space direction of
the ``null_motion`` decision comes from ``numpy.linalg.svd`` (the kernel: a generalized cross
product), signed by the shared convention :func:`~wag_gym.mechanics.instant.null_sign`.
"""

from __future__ import annotations

import itertools

import numpy as np

from wag_gym.mechanics.assembly import assemble, lcp_matrix, mode_friction_matrix, row_layout
from wag_gym.mechanics.contact import (
    CF_BETA,
    CF_GAP,
    CF_S,
    CF_VN,
    CF_VT,
    capsule_gap,
    contact_records,
)
from wag_gym.mechanics.forces import solve_forces_qp
from wag_gym.mechanics.hand import hand_dynamics
from wag_gym.mechanics.instant import (
    S_BAUMGARTE,
    S_NULL_DAMPING,
    S_RANK_TOL,
    counting_condition,
    null_sign,
    slip_direction,
)
from wag_gym.mechanics.kernel import (
    EV_CODE,
    EV_LINK,
    EV_PENETRATION,
    EV_TIME,
    EV_VN,
    EV_VT,
    FAIL_PAST_END,
    FAIL_QP,
    FAIL_REFERENCE_EVENT,
    N_EV,
)
from wag_gym.modes import NONE, SLIDE
from wag_gym.task import P_GX, P_GZ, P_IO, P_LEN, P_MO, P_MU
from wag_gym.trajectory import segment_state_measured

__all__ = ["segment_reference"]


def _null_target(p, codes, q, theta, JA, null_speed):
    """``null_speed * n`` with ``n`` the signed unit null vector of a rank-3 ``J_A`` (SVD)."""
    if null_speed == 0.0 or JA.shape[0] != 3:
        return np.zeros(4)
    _, sv, vt = np.linalg.svd(JA)
    if sv[-1] <= 1e-9 * sv[0]:
        return np.zeros(4)
    n = vt[-1].copy()
    return null_speed * null_sign(p, codes, q, theta, n) * n


def _theta_ddot(p, codes, q, qd, qdd, theta, thetad, s, null_speed=0.0):
    C = contact_records(p, q, qd, theta, thetad)
    GA, JA, _, _, bias, vel, gap = assemble(codes, C, np.ones(4), 0.0)
    lam = s[S_BAUMGARTE]
    Jp = np.linalg.pinv(JA)
    rhs = GA.T @ qdd + bias + 2 * lam * vel + lam**2 * gap
    target = _null_target(p, codes, q, theta, JA, null_speed)
    return Jp @ rhs - s[S_NULL_DAMPING] * ((np.eye(4) - Jp @ JA) @ thetad - target), C


def _min_minor(A):
    n = A.shape[0]
    scale = max(1.0, np.abs(A).max())
    return min(
        np.linalg.det(A[np.ix_(idx, idx)]) / scale**k
        for k in range(1, n + 1)
        for idx in itertools.combinations(range(n), k)
    )


def _outputs(n, rows, modes, fail, events=None, n_events=0):
    """The kernel's output tuple (events only under ``stop_on_event``)."""
    out = [v[:, 0] if v.shape[1] == 1 else v for v in rows.values()]
    return (n, *out, modes, fail, np.zeros((4, N_EV)) if events is None else events, n_events)


def segment_reference(
    p,
    codes_in,
    q_a,
    q_b,
    t_a,
    t_b,
    theta0,
    thetad0,
    n_steps,
    s,
    t_from,
    t_to,
    v_a,
    v_b,
    a_a,
    null_speed,
    stop_on_event,
    solver="daqp",
):
    """Same signature and outputs as ``segment_kernel`` (plus the QP ``solver`` name)."""
    n_all = n_steps + 1
    h = (t_to - t_from) / n_steps

    def segment_state(q_a, q_b, t_a, t_b, t):
        return segment_state_measured(q_a, q_b, v_a, v_b, a_a, t_a, t_b, t)

    rows = {
        k: np.zeros((n_all, w))
        for k, w in (
            ("T", 1),
            ("Q", 3),
            ("QD", 3),
            ("QDD", 3),
            ("TH", 4),
            ("THD", 4),
            ("THDD", 4),
            ("TAU", 4),
            ("FN", 4),
            ("FT", 4),
            ("VT", 4),
            ("GAP", 4),
            ("SPOS", 4),
            ("BETA", 4),
            ("SV", 4),
            ("MINOR", 1),
        )
    }
    rows["SPOS"][:] = np.nan
    rows["BETA"][:] = np.nan
    modes = np.zeros((n_all, 4), dtype=np.int64)
    fail = np.zeros(4)
    codes = codes_in.copy()
    Mo = np.array([p[P_MO], p[P_MO], p[P_IO]])
    go = np.array([p[P_MO] * p[P_GX], p[P_MO] * p[P_GZ], 0.0])
    mu = p[P_MU : P_MU + 4]  # per link (docs/modeling.md §4)
    theta, thetad = theta0.copy(), thetad0.copy()
    slip = np.zeros(4)
    events = np.zeros((4, N_EV))
    n_events = 0
    last = n_all - 1
    n = 0
    if counting_condition(codes):  # like the kernel: only the state at t_from
        fail[:3] = counting_condition(codes), t_from, -1
        rows["T"][0] = t_from
        rows["Q"][0], rows["QD"][0], rows["QDD"][0] = segment_state(q_a, q_b, t_a, t_b, t_from)
        rows["TH"][0], rows["THD"][0] = theta0, thetad0
        modes[0] = codes
        return _outputs(1, rows, modes, fail)

    def acc(t, th, thd):
        q, qd, qdd = segment_state(q_a, q_b, t_a, t_b, t)
        return _theta_ddot(p, codes, q, qd, qdd, th, thd, s, null_speed)[0]

    for i in range(n_all):
        t = t_from + i * h
        q, qd, qdd = segment_state(q_a, q_b, t_a, t_b, t)
        thdd, C = _theta_ddot(p, codes, q, qd, qdd, theta, thetad, s, null_speed)
        Ma, ga = hand_dynamics(p, theta, thetad)
        GA, JA, _, _, _, _, _ = assemble(codes, C, np.ones(4), mu)
        qdd_next = segment_state(q_a, q_b, t_a, t_b, t + h)[2]
        for k in range(4):
            if codes[k] == SLIDE:
                slip[k] = slip_direction(k, C, qdd, thdd, qdd_next, JA, GA, slip[k], s)
        GA, JA, GAmu, JAmu, _, _, _ = assemble(codes, C, slip, mu)
        sv = [np.linalg.svd(X, compute_uv=False) for X in (JA, JAmu, GA, GAmu)]
        code = 0
        for eq, X, v in zip((24, 25, 26, 27), (JA, JAmu, GA, GAmu), sv):
            if code == 0 and (X.shape[0] > X.shape[1] or v[-1] <= s[S_RANK_TOL] * max(1.0, v[0])):
                code = eq
        minor = _min_minor(lcp_matrix(GA, JA, GAmu, JAmu, Mo, Ma))
        if code == 0 and minor <= 1e-12:
            code = 28
        links, kinds, n_s, n_r = row_layout(codes)
        f = solve_forces_qp(GAmu, mode_friction_matrix(codes, mu), Mo * qdd - go, solver)
        if f is None:
            code = code or FAIL_QP
            f = np.zeros(len(links))
        tau = Ma @ thdd + ga + JAmu.T @ f
        for key, val in (
            ("T", t),
            ("Q", q),
            ("QD", qd),
            ("QDD", qdd),
            ("TH", theta),
            ("THD", thetad),
            ("THDD", thdd),
            ("TAU", tau),
            ("MINOR", minor),
        ):
            rows[key][i] = val
        rows["SV"][i] = [
            v[-1] if X.shape[0] <= X.shape[1] else 0.0 for X, v in zip((JA, JAmu, GA, GAmu), sv)
        ]
        modes[i] = codes
        for r, k in enumerate(links):
            if kinds[r] == 0:
                rows["FN"][i, k] = f[r]
                if codes[k] == SLIDE:
                    rows["FT"][i, k] = -mu[k] * slip[k] * f[r]
            else:
                rows["FT"][i, k] = f[r]
        for k in range(4):
            if codes[k] != NONE:
                rows["VT"][i, k] = C[k, CF_VT]
                rows["GAP"][i, k] = C[k, CF_GAP]
                rows["SPOS"][i, k] = C[k, CF_S]
                rows["BETA"][i, k] = C[k, CF_BETA]
            else:
                rows["GAP"][i, k] = capsule_gap(p, q, theta, k, C[k])
        n = i + 1
        if code:
            fail[:3] = code, t, -1
            break
        if i == last:
            break
        k1 = acc(t, theta, thetad)
        th2, thd2 = theta + 0.5 * h * thetad, thetad + 0.5 * h * k1
        k2 = acc(t + 0.5 * h, th2, thd2)
        th3, thd3 = theta + 0.5 * h * thd2, thetad + 0.5 * h * k2
        k3 = acc(t + 0.5 * h, th3, thd3)
        th4, thd4 = theta + h * thd3, thetad + h * k3
        k4 = acc(t + h, th4, thd4)
        theta = theta + h / 6 * (thetad + 2 * thd2 + 2 * thd3 + thd4)
        thetad = thetad + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        q1, qd1, _ = segment_state(q_a, q_b, t_a, t_b, t + h)
        C1 = contact_records(p, q1, qd1, theta, thetad)
        touching = [
            (k, g)
            for k in range(4)
            if codes[k] == NONE and (g := capsule_gap(p, q1, theta, k, C1[k])) <= 0.0
        ]
        if touching and not stop_on_event:
            fail[:3] = FAIL_REFERENCE_EVENT, t + h, -1  # out of the reference's scope
            break
        for k, g in touching:  # stop_on_event: the touch instant is the last one
            ev = events[n_events]
            ev[EV_TIME], ev[EV_LINK], ev[EV_PENETRATION] = t + h, k, -g
            ev[EV_VN], ev[EV_VT] = C1[k, CF_VN], C1[k, CF_VT]
            n_events += 1
            if not 0.0 <= C1[k, CF_S] <= p[P_LEN + k]:
                ev[EV_CODE] = FAIL_PAST_END
                fail[:] = FAIL_PAST_END, t + h, k, -g
                break
            last = i + 1
        if fail[0]:
            break
    return _outputs(n, rows, modes, fail, events, n_events)
