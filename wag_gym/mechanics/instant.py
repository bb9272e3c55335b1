"""One instant of the inverse problem (section 4.3): the pieces both solvers share.

* :func:`joint_acceleration`: eq. 33 with constraint stabilisation and null-space damping
  (:func:`joint_acceleration_from_records` on contact records already computed), optionally
  toward a target null-space motion (:func:`null_direction`, the ``null_motion`` decision);
* :func:`joint_motion_for_object_motion`: the same constraint rows at velocity level (eq. 15,
  18), the joint motion that carries the mode's contacts with an object motion, and
  :func:`object_feedback_motion`, both errors of the PyBullet executor's object-pose feedback
  at one measured state, and :func:`joint_motion_for_gap_closure`, the joint motion that closes
  contact gaps with the object held, and :func:`gap_closure_motion`, a closure and its rate at
  one state (the executor's contact feedback);
* :func:`slip_direction`: the sliding direction of eq. 10, including its undefined case at rest;
* :func:`impending_slip`: the sliding directions of a mode at the start of a segment;
* :func:`condition_checks`: the rank and P-matrix conditions (24)-(28) at the instant;
* :func:`counting_condition`: the counting conditions (22)-(23) of a mode.

Settings (``settings`` vector, see :class:`wag_gym.mechanics.inverse.SolverSettings`):
``[baumgarte, null_damping, slip_v_eps, slip_a_eps, rank_tol, gap_tol]``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from wag_gym.mechanics.assembly import constraint_rows, lcp_matrix, row_layout
from wag_gym.mechanics.contact import (
    CF_BT,
    CF_GT,
    CF_JT,
    CF_SD,
    CF_VN,
    CF_VT,
    N_FIELDS,
    contact_kinematics,
)
from wag_gym.mechanics.linalg import (
    cross_product_3x4,
    gram,
    matvec,
    min_principal_minor,
    rmatvec,
    solve_small,
    sym_eig_min_max,
)
from wag_gym.modes import NONE, ROLL, SLIDE

__all__ = [
    "joint_acceleration",
    "joint_acceleration_from_records",
    "joint_motion_for_object_motion",
    "joint_motion_for_gap_closure",
    "gap_closure_motion",
    "object_feedback_motion",
    "null_direction",
    "null_sign",
    "NULL_SPEED",
    "slip_direction",
    "impending_slip",
    "condition_checks",
    "counting_condition",
    "S_BAUMGARTE",
    "S_NULL_DAMPING",
    "S_SLIP_V_EPS",
    "S_SLIP_A_EPS",
    "S_RANK_TOL",
    "S_GAP_TOL",
    "N_SETTINGS",
]

S_BAUMGARTE, S_NULL_DAMPING, S_SLIP_V_EPS, S_SLIP_A_EPS, S_RANK_TOL, S_GAP_TOL = 0, 1, 2, 3, 4, 5
N_SETTINGS = 6

NULL_SPEED = 1.0
"""Joint speed [rad/s] of the null-space target at ``null_motion = +-1`` (docs/modeling.md §5)."""


@njit(cache=True, error_model="numpy")
def counting_condition(codes, n_theta=4, object_dof=3, rolling_rows=2):
    """Equation number of the first failed counting condition, (22) or (23), else 0."""
    n_r = 0
    n_s = 0
    for k in range(codes.shape[0]):
        if codes[k] == ROLL:
            n_r += 1
        elif codes[k] == SLIDE:
            n_s += 1
    if n_r + n_s > n_theta:
        return 22
    rows = rolling_rows * n_r + n_s
    if rows < object_dof or rows > n_theta:
        return 23
    return 0


@njit(cache=True, error_model="numpy")
def joint_acceleration(p, codes, q, qd, qdd, theta, thetad, C, settings, null_speed=0.0):
    """Joint acceleration for the prescribed object motion (eq. 33, with eq. 20 as printed fixed).

    Solves the acceleration-level constraint (eq. 20) of the mode's rows

        J_A theta_dd = G_A^T q_dd + b + 2 lam v + lam^2 gap

    with the minimum-norm solution ``J_A^+ (...)`` and damps the null-space motion of a redundant
    mode: ``theta_dd -= k (I - J_A^+ J_A) theta_d``. Eq. 33 prints ``J''_A theta_dot``; by eq. 20
    it is ``J'_A theta_dot`` (docs/modeling.md §5). The Baumgarte terms (rate ``lam``) pull the
    rows' relative velocity ``v`` and the normal gaps back to zero so that they do not drift; the
    null-space damping stops a sliding finger when the object stops at a switch (same section).

    With ``null_speed != 0`` (the ``null_motion`` decision times :data:`NULL_SPEED`) and a
    one-dimensional null space, the null-space motion is damped toward the target
    ``null_speed * n`` instead of zero, ``theta_dd -= k ((I - J_A^+ J_A) theta_d - null_speed n)``,
    with ``n`` the signed unit null vector of :func:`null_direction`; ``null_speed = 0`` is the
    damped minimum-norm solution, by the same arithmetic.

    Args:
        p: Packed task parameters.
        codes: Mode codes per link.
        q, qd, qdd: Object pose, velocity, acceleration.
        theta, thetad: Joint angles and velocities.
        C: Contact records to fill for the links in contact, shape (4, N_FIELDS).
        settings: Solver settings vector.
        null_speed: Target null-space joint speed [rad/s] (0: damp to zero).

    Returns:
        ``(theta_dd, ok)``; ``ok`` is False when ``J_A J_A^T`` is singular.
    """
    for k in range(4):
        if codes[k] != NONE:
            contact_kinematics(p, q, qd, theta, thetad, k, C[k])
    if null_speed != 0.0:
        target = null_direction(p, codes, q, theta, C)
        for j in range(4):
            target[j] *= null_speed
        return joint_acceleration_from_records(codes, C, qdd, thetad, settings, target)
    return joint_acceleration_from_records(codes, C, qdd, thetad, settings)


@njit(cache=True, error_model="numpy")
def joint_acceleration_from_records(codes, C, qdd, thetad, settings, null_target=None):
    """Eq. 33 as :func:`joint_acceleration`, with the contact records ``C`` already filled.

    Args:
        codes: Mode codes per link.
        C: Contact records of the state (the rows of the links in contact are read).
        qdd: Object acceleration.
        thetad: Joint velocities.
        settings: Solver settings vector.
        null_target: Target null-space joint velocity (in the null space of ``J_A``), or None
            for zero.

    Returns:
        ``(theta_dd, ok)`` as :func:`joint_acceleration`.
    """
    GA, JA, bias, vel, gap = constraint_rows(codes, C)
    lam = settings[S_BAUMGARTE]
    rhs = rmatvec(GA, qdd)
    for i in range(rhs.shape[0]):
        rhs[i] += bias[i] + 2.0 * lam * vel[i] + lam * lam * gap[i]
    JJt = gram(JA)
    y, ok = solve_small(JJt, rhs)
    thdd = rmatvec(JA, y)
    kn = settings[S_NULL_DAMPING]
    if kn != 0.0:
        z, ok2 = solve_small(JJt, matvec(JA, thetad))
        proj = rmatvec(JA, z)
        if null_target is None:
            for j in range(4):
                thdd[j] -= kn * (thetad[j] - proj[j])
        else:
            for j in range(4):
                thdd[j] -= kn * (thetad[j] - proj[j] - null_target[j])
        ok = ok and ok2
    return thdd, ok


@njit(cache=True, error_model="numpy")
def joint_motion_for_object_motion(codes, C, dq, damping=0.0):
    """The joint motion that keeps a mode's contact rows with an object motion (eq. 15, 18).

    The relative velocity of a contact row is ``v = G^T q_dot - J theta_dot`` (eq. 15; the
    normal row's is the rate of the gap). An object motion ``dq`` (a displacement or a
    velocity) leaves every row of the mode unchanged when the joints move by ``dtheta`` with
    ``J_A dtheta = G_A^T dq`` (the rows of eq. 18). With at most four rows the minimum-norm
    solution ``J_A^T (J_A J_A^T)^-1 G_A^T dq`` is returned (exact when ``J_A`` has full row
    rank; for a redundant mode the null-space part is zero); with more rows than joints (the
    whole-arm modes) the least-squares one ``(J_A^T J_A)^-1 J_A^T G_A^T dq``.

    With ``damping`` ``lambda > 0`` both are the damped least-squares solutions (Nakamura and
    Hanafusa 1986, Wampler 1986): ``J_A J_A^T + lambda^2 I`` (``J_A^T J_A + lambda^2 I``) in
    place of the Gram matrix. Along a singular direction of ``J_A`` with singular value
    ``sigma`` the gain is ``sigma / (sigma^2 + lambda^2)`` instead of ``1 / sigma``: at most
    ``1 / (2 lambda)``, so a mode near a singular configuration asks for a bounded joint
    motion, at the price of not meeting the rows exactly there.

    Args:
        codes: Mode codes per link.
        C: Contact records of the state (the rows of the links in contact are read).
        dq: Object motion (x, z, angle), a displacement [m, m, rad] or a velocity.
        damping: ``lambda`` [m] (the rows are in m/rad); 0 (default) is the exact solution.

    Returns:
        ``(dtheta, ok)``; ``ok`` is False (and ``dtheta`` zero) for a mode without contacts or
        a singular ``J_A J_A^T`` (``J_A^T J_A``).
    """
    GA, JA, _, _, _ = constraint_rows(codes, C)
    return _joint_motion_of_rows(JA, rmatvec(GA, dq), damping)


@njit(cache=True, error_model="numpy")
def joint_motion_for_gap_closure(codes, C, closure, damping=0.0):
    """The joint motion that closes each contact's gap by ``closure[k]`` with the object held.

    The normal row of a contact is the rate of its gap, ``v_N = G_N^T q_dot - J_N theta_dot``
    (eq. 15), so with the object at rest the joints close the gap of link ``k`` by ``d_k`` and
    keep every tangential row when ``J_A dtheta = b``, with ``b`` the closures on the normal
    rows and zero on the tangential ones. Solved as :func:`joint_motion_for_object_motion`
    (minimum norm, least squares for the whole-arm modes). The executor's contact feedback
    (:mod:`wag_gym.sim.executor`).

    Args:
        codes: Mode codes per link.
        C: Contact records of the state (the rows of the links in contact are read).
        closure: Per link, the gap to close [m] (or its rate [m/s]); links outside the mode are
            ignored.
        damping: As :func:`joint_motion_for_object_motion`'s.

    Returns:
        ``(dtheta, ok)``, as :func:`joint_motion_for_object_motion`.
    """
    _, JA, _, _, _ = constraint_rows(codes, C)
    links, kinds, _, _ = row_layout(codes)
    return _joint_motion_of_rows(JA, _normal_rows(links, kinds, closure), damping)


@njit(cache=True, error_model="numpy")
def gap_closure_motion(codes, C, closure, closure_rate, damping=0.0):
    """:func:`joint_motion_for_gap_closure` of a closure and of its rate at one state, the
    constraint rows built once (the executor's contact feedback, one compiled call per physics
    step).

    Returns:
        ``(dtheta, dtheta_dot)``, zero where ``J_A`` is singular.
    """
    _, JA, _, _, _ = constraint_rows(codes, C)
    links, kinds, _, _ = row_layout(codes)
    dtheta, _ = _joint_motion_of_rows(JA, _normal_rows(links, kinds, closure), damping)
    dtheta_dot, _ = _joint_motion_of_rows(JA, _normal_rows(links, kinds, closure_rate), damping)
    return dtheta, dtheta_dot


@njit(cache=True, error_model="numpy")
def _normal_rows(links, kinds, closure):
    """The right-hand side with ``closure[k]`` on link ``k``'s normal row, zero elsewhere."""
    rhs = np.zeros(links.shape[0])
    for i in range(links.shape[0]):
        if kinds[i] == 0:
            rhs[i] = closure[links[i]]
    return rhs


@njit(cache=True, error_model="numpy")
def _joint_motion_of_rows(JA, rhs, damping):
    """``J_A dtheta = rhs``: the minimum-norm solution for at most four rows, least squares for
    more, damped by ``damping`` ``lambda`` (:func:`joint_motion_for_object_motion`);
    ``(zeros, False)`` without rows or for a singular system."""
    m = JA.shape[0]
    if m == 0:
        return np.zeros(4), False
    G = gram(JA) if m <= 4 else gram(JA.T.copy())
    if damping > 0.0:
        for i in range(G.shape[0]):
            G[i, i] += damping * damping
    if m <= 4:
        y, ok = solve_small(G, rhs)
        dtheta = rmatvec(JA, y)
    else:
        dtheta, ok = solve_small(G, rmatvec(JA, rhs))
    if not ok:
        return np.zeros(4), False
    return dtheta, True


@njit(cache=True, error_model="numpy")
def object_feedback_motion(p, codes, q, qd, theta, thetad, dq, dqd, C, damping=0.0):
    """:func:`joint_motion_for_object_motion` of a pose error ``dq`` and a velocity error
    ``dqd`` at one measured state, its contact records filled once (the executor's object-pose
    feedback, one compiled call per physics step).

    Args:
        p: Packed task parameters.
        codes: Mode codes per link.
        q, qd, theta, thetad: The measured object pose and velocity, joint angles and velocities.
        dq, dqd: The object's pose and velocity errors (plan minus measured).
        C: Contact records to fill for the links in contact, shape (4, N_FIELDS).
        damping: As :func:`joint_motion_for_object_motion`'s.

    Returns:
        ``(dtheta, dtheta_dot)``, zero where ``J_A`` is singular.
    """
    for k in range(4):
        if codes[k] != NONE:
            contact_kinematics(p, q, qd, theta, thetad, k, C[k])
    dtheta, _ = joint_motion_for_object_motion(codes, C, dq, damping)
    dtheta_dot, _ = joint_motion_for_object_motion(codes, C, dqd, damping)
    return dtheta, dtheta_dot


@njit(cache=True, error_model="numpy")
def null_sign(p, codes, q, theta, n):
    """Sign convention of a null-space direction ``n`` of ``J_A`` (the ``null_motion`` decision).

    ``+1`` when moving the joints along ``n`` with the object held still makes the sliding
    contact that this motion moves fastest along its link (largest ``|ds/dt|`` among the
    mode's sliding links, the first on a tie) move toward the link's tip (its position ``s``
    along the link increases, ``ds/dt`` of eq. 15's contact kinematics), ``-1`` when toward the
    joint. In RS modes this is the one sliding contact; in 3S the one on the finger whose joints
    the null space moves (the others' rates vanish up to rounding). Where every rate is below
    1e-12 m/s per rad/s (or no link slides) but the motion moves a free link (a released
    finger's link, docs/modeling.md §4: the null space is its free joint), ``+1`` when the free
    link that moves fastest along its normal separates from the object (relative normal
    velocity ``CF_VN > 0``, eq. 15): positive opens the released link, negative closes it
    toward a re-grasp. Else the sign that makes the largest-magnitude component of ``n``
    (first such index) positive.

    Args:
        p: Packed task parameters.
        codes: Mode codes per link.
        q: Object pose.
        theta: Joint angles.
        n: Candidate direction, shape (4,).

    Returns:
        ``+1.0`` or ``-1.0``.
    """
    rate = 0.0
    rec = np.zeros(N_FIELDS)
    for k in range(4):
        if codes[k] == SLIDE:
            contact_kinematics(p, q, np.zeros(3), theta, n, k, rec)
            if abs(rec[CF_SD]) > abs(rate):
                rate = rec[CF_SD]
    if abs(rate) <= 1e-12:
        for k in range(4):
            if codes[k] == NONE:
                contact_kinematics(p, q, np.zeros(3), theta, n, k, rec)
                if abs(rec[CF_VN]) > abs(rate):
                    rate = rec[CF_VN]
    if abs(rate) <= 1e-12:
        big = 0
        for j in range(4):
            if abs(n[j]) > abs(n[big]):
                big = j
        rate = n[big]
    return -1.0 if rate < 0.0 else 1.0


@njit(cache=True, error_model="numpy")
def null_direction(p, codes, q, theta, C):
    """Signed unit vector ``n`` of a one-dimensional null space of ``J_A`` (eq. 18, 33).

    For a mode with 3 constraint rows on the 4 joints (RS, 3S: ``n_theta = 2 n_R + n_S + 1``)
    the null space of a full-rank ``J_A`` is spanned by the generalized cross product of its
    rows, ``n_j = (-1)^j det(J_A without column j)``; it is normalised and signed by
    :func:`null_sign` (positive: the sliding contact moves toward the link's tip). Modes whose
    null space is 0-dimensional (4 rows) or, for a rank-deficient ``J_A``, more than
    1-dimensional get ``n = 0``: the ``null_motion`` decision is then a no-op.

    Args:
        p: Packed task parameters.
        codes: Mode codes per link.
        q: Object pose.
        theta: Joint angles.
        C: Contact records of the state (rows of the links in contact filled).

    Returns:
        Shape (4,): ``n`` or zeros.
    """
    _, JA, _, _, _ = constraint_rows(codes, C)
    n = np.zeros(4)
    if JA.shape[0] != 3:
        return n
    scale = 1.0
    for r in range(3):
        row = 0.0
        for c in range(4):
            row += JA[r, c] * JA[r, c]
        scale *= np.sqrt(row)
    n = cross_product_3x4(JA)
    norm = np.sqrt(np.sum(n * n))
    if not norm > 1e-9 * scale:  # rank-deficient J_A: no 1-D null space
        return np.zeros(4)
    for j in range(4):
        n[j] /= norm
    sgn = null_sign(p, codes, q, theta, n)
    for j in range(4):
        n[j] *= sgn
    return n


@njit(cache=True, error_model="numpy")
def slip_direction(k, C, qdd, thdd, qdd_next, JA, GA, previous, settings):
    """Sliding direction ``sign(v_T)`` of link ``k`` for eq. 10, defined also at rest.

    Rule (docs/modeling.md §4): ``sign(v_T)`` when ``|v_T| >= slip_v_eps``; otherwise the previous
    instant's direction (so a contact slowing to rest at a switch keeps its direction); with no
    previous direction (start of a segment or a new contact), the direction of the impending
    slip: the sign of the relative tangential acceleration ``a_T = G_T^T q_dd - J_T theta_dd +
    b_T`` when ``|a_T| >= slip_a_eps``, else the one-step look-ahead ``a_T`` under the next
    instant's object acceleration ``q_dd_next`` with the mode's minimum-norm joint acceleration
    (at rest ``a_T`` vanishes with ``q_dd``; the segment's quintic makes ``q_dd`` grow from 0).
    ``+1`` when everything vanishes (no motion at all).

    Args:
        k: Link index.
        C: Contact records (row ``k`` filled).
        qdd, thdd: Object and joint accelerations at the instant.
        qdd_next: Object acceleration at the next instant.
        JA, GA: The mode's ``J_A``, ``G_A`` at the instant.
        previous: Previous direction (+-1) or 0 for none.
        settings: Solver settings vector.

    Returns:
        ``+1.0`` or ``-1.0``.
    """
    vT = C[k, CF_VT]
    if abs(vT) >= settings[S_SLIP_V_EPS]:
        return 1.0 if vT > 0.0 else -1.0
    if previous != 0.0:
        return previous
    aT = C[k, CF_BT]
    for r in range(3):
        aT += C[k, CF_GT + r] * qdd[r]
    for c in range(4):
        aT -= C[k, CF_JT + c] * thdd[c]
    if abs(aT) < settings[S_SLIP_A_EPS]:
        y, _ = solve_small(gram(JA), rmatvec(GA, qdd_next))
        th_next = rmatvec(JA, y)
        aT = 0.0
        for r in range(3):
            aT += C[k, CF_GT + r] * qdd_next[r]
        for c in range(4):
            aT -= C[k, CF_JT + c] * th_next[c]
    return -1.0 if aT < 0.0 else 1.0


@njit(cache=True, error_model="numpy")
def impending_slip(codes, C, qdd, thetad, rest_direction, settings):
    """Sliding directions (eq. 10) of a mode's sliding links at the first instant of a segment.

    :func:`slip_direction` with no previous direction, the mode's joint acceleration of eq. 33
    (:func:`joint_acceleration_from_records`) and, as the look-ahead acceleration, ``qdd`` itself
    or, when the object is at rest (``qdd = 0``, a switching time), ``rest_direction``: the next
    segment accelerates along the straight nominal line (eq. 29-30), ``q_goal - q_start``.

    Args:
        codes: Mode codes per link.
        C: Contact records of the state (the rows of the links in contact are read).
        qdd: Object acceleration.
        thetad: Joint velocities.
        rest_direction: Look-ahead object acceleration when ``qdd`` vanishes.
        settings: Solver settings vector.

    Returns:
        Shape (4,): ``+-1`` for the sliding links, 0 for the others.
    """
    qdd_next = rest_direction
    for r in range(3):
        if qdd[r] != 0.0:
            qdd_next = qdd
    thdd, _ = joint_acceleration_from_records(codes, C, qdd, thetad, settings)
    GA, JA, _, _, _ = constraint_rows(codes, C)
    slip = np.zeros(4)
    for k in range(4):
        if codes[k] == SLIDE:
            slip[k] = slip_direction(k, C, qdd, thdd, qdd_next, JA, GA, 0.0, settings)
    return slip


@njit(cache=True, error_model="numpy")
def condition_checks(GA, JA, GAmu, JAmu, Ma, Mo_diag, settings):
    """Rank conditions (24)-(27) and the P-matrix condition (28) at one instant.

    A rank condition holds when the matrix's smallest singular value exceeds
    ``rank_tol * max(1, largest)``; singular values come from the Gram matrices' eigenvalues.

    Returns:
        ``(code, sv, min_minor)``: the first failed equation number (0 if all hold), the smallest
        singular values of ``(J_A, J_Amu, G_A, G_Amu)`` and the smallest scaled principal minor of
        ``A`` (eq. 21).
    """
    sv = np.zeros(4)
    tol = settings[S_RANK_TOL]
    m = JA.shape[0]
    code = 0
    mats = (JA, JAmu, GA, GAmu)
    eqs = (24, 25, 26, 27)
    rolling_only = True  # then J_Amu = J_A and G_Amu = G_A
    for r in range(JA.shape[0]):
        for c in range(4):
            if JAmu[r, c] != JA[r, c]:
                rolling_only = False
    for i in range(4):
        X = mats[i]
        if X.shape[0] > X.shape[1]:
            sv[i] = 0.0
            if code == 0:
                code = eqs[i]
            continue
        if rolling_only and i % 2 == 1:
            sv[i] = sv[i - 1]
        else:
            lo, hi = sym_eig_min_max(gram(X))
            sv[i] = np.sqrt(max(lo, 0.0))
            if sv[i] <= tol * max(1.0, np.sqrt(max(hi, 0.0))) and code == 0:
                code = eqs[i]
        if sv[i] <= tol * max(1.0, sv[i]) and code == 0:
            code = eqs[i]
    if m == 0:
        return 28 if code == 0 else code, sv, -np.inf
    A = lcp_matrix(GA, JA, GAmu, JAmu, Mo_diag, Ma)
    minor = min_principal_minor(A)
    if minor <= 1e-12 and code == 0:
        code = 28
    return code, sv, minor
