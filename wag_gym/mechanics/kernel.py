"""The compiled inner loop of the inverse problem over one segment (section 4.3).

Python callers use :func:`wag_gym.mechanics.inverse.solve_segment`; this module only holds the
numba kernel and the layout of what it returns.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from wag_gym.failures import FailureCode
from wag_gym.mechanics.assembly import (
    assemble,
    constraint_rows,
    mode_friction_matrix,
    row_layout,
    sliding_substitution,
)
from wag_gym.mechanics.contact import (
    CF_BETA,
    CF_GAP,
    CF_S,
    CF_VN,
    CF_VT,
    N_FIELDS,
    capsule_gap,
    contact_kinematics,
)
from wag_gym.mechanics.forces import (
    FORCE_FRICTION,
    FORCE_OK,
    FORCE_QP_INFEASIBLE,
    FORCE_TENSILE,
    solve_forces_closed_form,
)
from wag_gym.mechanics.hand import hand_dynamics
from wag_gym.mechanics.instant import (
    S_GAP_TOL,
    S_SLIP_V_EPS,
    condition_checks,
    counting_condition,
    joint_acceleration,
    slip_direction,
)
from wag_gym.mechanics.linalg import gram, matvec, rmatvec, solve_small
from wag_gym.modes import NONE, ROLL, SLIDE
from wag_gym.task import P_GX, P_GZ, P_IO, P_LEN, P_MO, P_MU
from wag_gym.trajectory import segment_state_measured

# Failure codes beyond the paper's equation numbers (22-28), as plain ints for the kernels.
FAIL_QP = int(FailureCode.QP_INFEASIBLE)
FAIL_TENSILE = int(FailureCode.TENSILE_NORMAL_FORCE)
FAIL_FRICTION = int(FailureCode.OUTSIDE_FRICTION_PYRAMID)
FAIL_PAST_END = int(FailureCode.CONTACT_PAST_LINK_END)
FAIL_PENETRATION = int(FailureCode.PENETRATION)
FAIL_SEPARATION = int(FailureCode.SEPARATION)
FAIL_NONFINITE = int(FailureCode.NON_FINITE)
FAIL_REFERENCE_EVENT = int(FailureCode.REFERENCE_CONTACT_EVENT)

# Columns of the event table.
EV_TIME, EV_LINK, EV_PENETRATION, EV_VN, EV_VT, EV_CHAR, EV_DTHETA, EV_CODE = range(8)
N_EV = 8


@njit(cache=True, error_model="numpy")
def object_terms(p):
    """The object's diagonal inertia ``M_o`` and gravity wrench ``g_o`` (eq. 12), shape (3,)."""
    Mo = np.array([p[P_MO], p[P_MO], p[P_IO]])
    go = np.array([p[P_MO] * p[P_GX], p[P_MO] * p[P_GZ], 0.0])
    return Mo, go


@njit(cache=True, error_model="numpy")
def force_failure_code(status, rank_code):
    """The failure code of a ``FORCE_*`` status of eq. 32 (0 for ``FORCE_OK``).

    ``FORCE_RANK`` (``G_Amu`` without full rank, so no closed form) gives ``rank_code``: the
    segment kernel reports it as eq. 27, the check at a switching instant as ``FAIL_QP``.
    """
    if status == FORCE_OK:
        return 0
    if status == FORCE_TENSILE:
        return FAIL_TENSILE
    if status == FORCE_FRICTION:
        return FAIL_FRICTION
    if status == FORCE_QP_INFEASIBLE:
        return FAIL_QP
    return rank_code


@njit(cache=True, error_model="numpy")
def _rk4_step(p, codes, traj, t, h, theta, thetad, a1, C, settings, null_speed):
    """One classical RK4 step of (theta, theta_dot); ``a1`` is theta_dd at the step's start.

    ``traj = (q_a, q_b, v_a, v_b, a_a, t_a, t_b)`` is the segment polynomial
    (:func:`~wag_gym.trajectory.segment_state_measured`).
    """
    q_a, q_b, v_a, v_b, a_a, t_a, t_b = traj
    hh = 0.5 * h
    q2, qd2, qdd2 = segment_state_measured(q_a, q_b, v_a, v_b, a_a, t_a, t_b, t + hh)
    th2 = np.empty(4)
    thd2 = np.empty(4)
    for j in range(4):
        th2[j] = theta[j] + hh * thetad[j]
        thd2[j] = thetad[j] + hh * a1[j]
    a2, ok2 = joint_acceleration(p, codes, q2, qd2, qdd2, th2, thd2, C, settings, null_speed)
    th3 = np.empty(4)
    thd3 = np.empty(4)
    for j in range(4):
        th3[j] = theta[j] + hh * thd2[j]
        thd3[j] = thetad[j] + hh * a2[j]
    a3, ok3 = joint_acceleration(p, codes, q2, qd2, qdd2, th3, thd3, C, settings, null_speed)
    q4, qd4, qdd4 = segment_state_measured(q_a, q_b, v_a, v_b, a_a, t_a, t_b, t + h)
    th4 = np.empty(4)
    thd4 = np.empty(4)
    for j in range(4):
        th4[j] = theta[j] + h * thd3[j]
        thd4[j] = thetad[j] + h * a3[j]
    a4, ok4 = joint_acceleration(p, codes, q4, qd4, qdd4, th4, thd4, C, settings, null_speed)
    theta_new = np.empty(4)
    thetad_new = np.empty(4)
    h6 = h / 6.0
    for j in range(4):
        theta_new[j] = theta[j] + h6 * (thetad[j] + 2.0 * thd2[j] + 2.0 * thd3[j] + thd4[j])
        thetad_new[j] = thetad[j] + h6 * (a1[j] + 2.0 * a2[j] + 2.0 * a3[j] + a4[j])
    return theta_new, thetad_new, ok2 and ok3 and ok4


@njit(cache=True, error_model="numpy")
def segment_kernel(
    p,
    codes_in,
    q_a,
    q_b,
    t_a,
    t_b,
    theta0,
    thetad0,
    n_steps,
    settings,
    t_from,
    t_to,
    v_a,
    v_b,
    a_a,
    null_speed,
    stop_on_event,
):
    """Solve the inverse problem on one segment; see ``inverse.solve_segment``.

    The object follows the segment polynomial from ``q_a`` (velocity ``v_a``, acceleration
    ``a_a``) at ``t_a`` to ``q_b`` (``v_b``, at rest in acceleration) at ``t_b`` (eq. 29-30 when
    the velocities and ``a_a`` vanish; :func:`~wag_gym.trajectory.segment_state_measured`); the
    hand is solved over
    ``[t_from, t_to]`` within it, from ``theta0, thetad0`` at ``t_from``, in ``n_steps`` steps.
    ``null_speed`` [rad/s] is the null-space target of eq. 33 (``instant.joint_acceleration``).
    With ``stop_on_event`` a touch ends the segment: the touch instant is the last one, with
    the mode unchanged, and the event's ``EV_CHAR`` is 0 (the new link's mode is not chosen);
    otherwise the touching link joins the mode. Friction is per link (``P_MU``): a sliding
    contact's force ``f_T = -mu_k sign(v_T) f_N`` (eq. 9-11, 19) and a rolling contact's pyramid
    (eq. 4-5) in the force problem of eq. 32 use the coefficient of the contact's link ``k``.

    Returns:
        ``(n, T, Q, QD, QDD, TH, THD, THDD, TAU, FN, FT, VT, GAP, SPOS, BETA, SV, MINOR, MODES,
        fail, events, n_events)``: ``n`` instants were computed (``n_steps + 1`` on success);
        ``fail = [code, time, link, value]`` (code 0: feasible).
    """
    n_all = n_steps + 1
    h = (t_to - t_from) / n_steps
    traj = (q_a, q_b, v_a, v_b, a_a, t_a, t_b)
    T = np.zeros(n_all)
    Q = np.zeros((n_all, 3))
    QD = np.zeros((n_all, 3))
    QDD = np.zeros((n_all, 3))
    TH = np.zeros((n_all, 4))
    THD = np.zeros((n_all, 4))
    THDD = np.zeros((n_all, 4))
    TAU = np.zeros((n_all, 4))
    FN = np.zeros((n_all, 4))
    FT = np.zeros((n_all, 4))
    VT = np.zeros((n_all, 4))
    GAP = np.zeros((n_all, 4))
    SPOS = np.full((n_all, 4), np.nan)
    BETA = np.full((n_all, 4), np.nan)
    SV = np.zeros((n_all, 4))
    MINOR = np.zeros(n_all)
    MODES = np.zeros((n_all, 4), dtype=np.int64)
    fail = np.zeros(4)
    events = np.zeros((4, N_EV))
    n_events = 0

    codes = codes_in.copy()
    theta = theta0.copy()
    thetad = thetad0.copy()
    slip = np.zeros(4)
    C = np.zeros((4, N_FIELDS))
    free_gap = np.full(4, np.nan)  # capsule distance of links not in contact, at the instant
    Mo, go = object_terms(p)
    mu = p[P_MU : P_MU + 4]  # per link (docs/modeling.md §4)
    gap_tol = settings[S_GAP_TOL]
    code = counting_condition(codes)
    n = 0
    n_loop = n_all
    last = n_all - 1  # index of the last instant (earlier when a touch stops the segment)
    if code != 0:  # record the state at t_from only, so that callers always get one instant
        fail[0], fail[1], fail[2] = code, t_from, -1
        T[0] = t_from
        Q[0], QD[0], QDD[0] = segment_state_measured(q_a, q_b, v_a, v_b, a_a, t_a, t_b, t_from)
        TH[0] = theta
        THD[0] = thetad
        MODES[0] = codes
        n = 1
        n_loop = 0
    for i in range(n_loop):
        t = t_from + i * h
        q, qd, qdd = segment_state_measured(q_a, q_b, v_a, v_b, a_a, t_a, t_b, t)
        thdd, ok = joint_acceleration(p, codes, q, qd, qdd, theta, thetad, C, settings, null_speed)
        Ma, ga = hand_dynamics(p, theta, thetad)
        # sliding directions (eq. 10) need J_A, G_A of the mode
        GA, JA, _, _, _ = constraint_rows(codes, C)
        qdd_next = segment_state_measured(q_a, q_b, v_a, v_b, a_a, t_a, t_b, t + h)[2]
        for k in range(4):
            if codes[k] == SLIDE:
                slip[k] = slip_direction(k, C, qdd, thdd, qdd_next, JA, GA, slip[k], settings)
        GAmu, JAmu = sliding_substitution(codes, C, slip, mu, GA, JA)
        code, sv, minor = condition_checks(GA, JA, GAmu, JAmu, Ma, Mo, settings)
        if not ok and code == 0:
            code = 24
        links, kinds, n_s, n_r = row_layout(codes)
        B = mode_friction_matrix(codes, mu)
        f, fstatus, frow = solve_forces_closed_form(GAmu, B, Mo * qdd - go, n_s, n_r)
        tau = matvec(Ma, thdd) + ga + rmatvec(JAmu, f)

        T[i] = t
        Q[i] = q
        QD[i] = qd
        QDD[i] = qdd
        TH[i] = theta
        THD[i] = thetad
        THDD[i] = thdd
        TAU[i] = tau
        SV[i] = sv
        MINOR[i] = minor
        MODES[i] = codes
        fail_link = -1
        value = 0.0
        for r in range(links.shape[0]):
            k = links[r]
            if kinds[r] == 0:
                FN[i, k] = f[r]
                if codes[k] == SLIDE:
                    FT[i, k] = -mu[k] * slip[k] * f[r]  # eq. 9-11 on link k
            else:
                FT[i, k] = f[r]
        for k in range(4):
            if codes[k] != NONE:
                VT[i, k] = C[k, CF_VT]
                GAP[i, k] = C[k, CF_GAP]
                SPOS[i, k] = C[k, CF_S]
                BETA[i, k] = C[k, CF_BETA]
                if code == 0 and not 0.0 <= C[k, CF_S] <= p[P_LEN + k]:
                    code, fail_link, value = FAIL_PAST_END, k, C[k, CF_S]
                if code == 0 and C[k, CF_GAP] < -gap_tol:
                    code, fail_link, value = FAIL_PENETRATION, k, C[k, CF_GAP]
                if code == 0 and C[k, CF_GAP] > gap_tol:
                    code, fail_link, value = FAIL_SEPARATION, k, C[k, CF_GAP]
            else:
                if np.isnan(free_gap[k]):
                    contact_kinematics(p, q, qd, theta, thetad, k, C[k])
                    free_gap[k] = capsule_gap(p, q, theta, k, C[k])
                GAP[i, k] = free_gap[k]
        if code == 0 and fstatus != FORCE_OK:
            code = force_failure_code(fstatus, 27)
            if frow >= 0:
                fail_link = links[frow] if frow < n_s else links[n_s + (frow - n_s) % n_r]
        n = i + 1
        if code != 0:
            fail[0], fail[1], fail[2], fail[3] = code, t, fail_link, value
            break
        if i == last:
            break
        theta, thetad, ok = _rk4_step(
            p, codes, traj, t, h, theta, thetad, thdd, C, settings, null_speed
        )
        if not (ok and np.all(np.isfinite(theta)) and np.all(np.isfinite(thetad))):
            fail[0], fail[1], fail[2] = FAIL_NONFINITE, t + h, -1
            break
        # contact events: a link not in contact touching the object joins the mode
        t1 = t + h
        q1, qd1, _ = segment_state_measured(q_a, q_b, v_a, v_b, a_a, t_a, t_b, t1)
        free_gap[:] = np.nan
        for k in range(4):
            if codes[k] != NONE:
                continue
            contact_kinematics(p, q1, qd1, theta, thetad, k, C[k])
            g = capsule_gap(p, q1, theta, k, C[k])
            free_gap[k] = g
            if g > 0.0:
                continue
            ev = events[n_events]
            ev[EV_TIME] = t1
            ev[EV_LINK] = k
            ev[EV_PENETRATION] = -g
            ev[EV_VN] = C[k, CF_VN]
            ev[EV_VT] = C[k, CF_VT]
            if stop_on_event:  # the touch ends the segment; the caller picks the new mode
                ev[EV_CHAR] = 0
                n_events += 1
                ecode = 0
                if not 0.0 <= C[k, CF_S] <= p[P_LEN + k]:
                    ecode = FAIL_PAST_END
                ev[EV_CODE] = ecode
                if ecode != 0:
                    fail[0], fail[1], fail[2], fail[3] = ecode, t1, k, -g
                    break
                last = i + 1
                continue
            sliding = abs(C[k, CF_VT]) >= settings[S_SLIP_V_EPS]
            codes[k] = SLIDE if sliding else ROLL
            ev[EV_CHAR] = codes[k]
            slip[k] = 0.0
            n_events += 1
            ecode = counting_condition(codes)
            if ecode == 0 and not 0.0 <= C[k, CF_S] <= p[P_LEN + k]:
                ecode = FAIL_PAST_END
            ev[EV_CODE] = ecode
            if ecode != 0:
                fail[0], fail[1], fail[2], fail[3] = ecode, t1, k, -g
                break
            # inelastic touch: smallest joint-velocity change that satisfies the new rows (eq. 18)
            for kk in range(4):
                if codes[kk] != NONE:
                    contact_kinematics(p, q1, qd1, theta, thetad, kk, C[kk])
            GA, JA, _, _, _, vel, _ = assemble(codes, C, np.ones(4), mu)
            y, _ = solve_small(gram(JA), vel)
            dth = rmatvec(JA, y)
            thetad = thetad + dth
            ev[EV_DTHETA] = np.sqrt(np.sum(dth * dth))
        if fail[0] != 0:
            n = i + 1
            break
    return (
        n,
        T,
        Q,
        QD,
        QDD,
        TH,
        THD,
        THDD,
        TAU,
        FN,
        FT,
        VT,
        GAP,
        SPOS,
        BETA,
        SV,
        MINOR,
        MODES,
        fail,
        events,
        n_events,
    )


def announce_compilation(stream=None) -> bool:
    """Say once on stderr when numba's on-disk cache of the kernels is missing.

    The kernels are compiled with ``cache=True``: the first run on a machine compiles them (about
    a minute on 2 CPUs), later runs load them from ``__pycache__`` (or ``NUMBA_CACHE_DIR``).

    Returns:
        Whether the notice was printed.
    """
    import os
    import sys

    try:
        index = segment_kernel._cache._cache_file._index_path  # numba's own cache index
    except AttributeError:  # another numba layout: say nothing rather than guess
        return False
    if os.path.exists(index):
        return False
    print(
        "wag_gym: compiling the numba kernels for the first run on this machine (about a "
        "minute); later runs load them from the cache",
        file=stream or sys.stderr,
    )
    return True


announce_compilation()
