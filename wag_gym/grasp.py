"""The initial grasp: joint angles at t = 0 with the second links touching the object.

The paper does not give the initial joint angles, so they are derived (docs/modeling.md,
section 3) by a reproducible procedure, which randomized tasks reuse:

1. **Contact points.** For each finger, points on the ellipse at ``n_points`` equally spaced
   parameter angles ``psi`` (body point ``(a cos psi, b sin psi)``) whose inward normal has a
   component toward the palm (``N_z < 0``), i.e. the far side of the object, so that the fingers
   can push the object up against gravity.
2. **Inverse kinematics, analytically.** The distal link's axis must be tangent to the ellipse
   offset by the link radius: it passes through ``A = E + r n`` (``n`` the outward normal) along
   ``u2 = +-perp(n)``. The knuckle ``K = A - s u2`` must be at distance ``l1`` from the finger's
   first joint, a quadratic in the contact position ``s``; roots with ``s`` in
   ``[s_margin, l2 - s_margin]`` give ``theta = (angle(K - O), angle(u2) - angle(K - O))``.
3. **Admissibility.** Both links stay on the object's side of the palm (``z > 0``), the proximal
   link clears the object by at least ``clearance``, and the two fingers do not cross.
4. **Static equilibrium.** For each pair of finger solutions the object must be holdable at rest
   in the all-rolling mode ``-R-R`` with friction to spare: the smallest friction coefficient
   for which a force solution of eq. 12 with ``f_N >= 0`` exists (bisection on ``mu`` with the
   interval test of eq. 32) must not exceed ``mu / (1 + friction_margin)``, and (22)-(28) must
   hold. With per-link friction (``TaskParams.link_mu``) the test is eq. 32 at rest with each
   contact's pyramid (eq. 4-5) at its own link's ``mu / (1 + friction_margin)``, which is the
   same test when all links have one ``mu``.
5. **Choice.** The admissible pairs are ranked by their static torque ``tau^T tau`` (the cost
   integrand of eq. 31 at t = 0). The first, in that order, whose all-rolling single-segment
   plan ``-R-R`` over ``[0, t_goal]`` stays feasible to the goal is chosen; if none does, the one
   whose all-rolling plan gets furthest (ties: less torque). This keeps the default task
   solvable by rolling alone and leaves the choice of switches to the planners; the least-torque
   grasp would let a first link hit the object at t = 1.25 s (see ``tests/test_grasp_task.py``).
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import numpy as np

from wag_gym.mechanics.assembly import assemble, friction_matrix, mode_friction_matrix
from wag_gym.mechanics.contact import CF_GAP, CF_S, N_FIELDS, capsule_gap, contact_kinematics
from wag_gym.mechanics.forces import FORCE_OK, solve_forces_closed_form
from wag_gym.mechanics.hand import hand_dynamics, link_points
from wag_gym.mechanics.instant import condition_checks
from wag_gym.mechanics.inverse import SolverSettings, solve_segment
from wag_gym.modes import ContactMode
from wag_gym.task import TaskParams

__all__ = ["Grasp", "GraspCandidate", "admissible_grasps", "initial_grasp", "required_friction"]


@dataclass(frozen=True)
class Grasp:
    """An initial grasp.

    Attributes:
        theta: Joint angles [rad], shape (4,).
        contact_points: Contact points of the two distal links in the hand frame, shape (2, 2).
        contact_positions: Contact positions along the distal links from the knuckles [m].
        mu_required: Smallest friction coefficient that holds the object statically, the same
            at both contacts (:func:`required_friction`; with ``link_mu`` it is not the
            admissibility test, which uses each link's own coefficient).
        static_torque: Joint torques holding the object at rest (min-norm forces, eq. 32).
        clearances: Capsule distance of the two proximal links to the object [m].
        n_candidates: How many admissible finger-pair candidates were compared.
        rolling_reach: How far [s] the all-rolling plan from this grasp stays feasible
            (``t_goal`` when it reaches the goal).
    """

    theta: np.ndarray
    contact_points: np.ndarray
    contact_positions: np.ndarray
    mu_required: float
    static_torque: np.ndarray
    clearances: np.ndarray
    n_candidates: int
    rolling_reach: float


def _link_mu(task: TaskParams) -> np.ndarray:
    """The per-link friction coefficients of ``task`` as the kernels take them, shape (4,)."""
    return np.array(task.link_friction)


def _static_terms(task: TaskParams, theta: np.ndarray, mode: ContactMode):
    p = task.packed()
    q = np.asarray(task.q_start)
    C = np.zeros((4, N_FIELDS))
    for k in mode.contacts:
        contact_kinematics(p, q, np.zeros(3), theta, np.zeros(4), k, C[k])
    GA, JA, GAmu, JAmu, _, _, _ = assemble(mode.codes, C, np.ones(4), _link_mu(task))
    Mo = np.array([task.object_mass, task.object_mass, task.object_inertia])
    go = np.array([task.object_mass * task.gravity[0], task.object_mass * task.gravity[1], 0.0])
    return p, C, GA, JA, GAmu, JAmu, Mo, go


def required_friction(
    task: TaskParams, theta: np.ndarray, mode: ContactMode | str = "-R-R", mu_max: float = 10.0
) -> float:
    """Smallest friction coefficient holding the object at rest with all contacts rolling.

    Bisection on ``mu`` over the feasibility of eq. 32 with ``q_ddot = 0``, one ``mu`` at every
    contact: a property of the grasp's geometry, independent of the task's friction (``mu`` and
    ``link_mu``). Returns ``inf`` when no friction up to ``mu_max`` suffices.
    """
    mode = ContactMode.parse(mode)
    _, _, GA, _, _, _, _, go = _static_terms(task, theta, mode)
    n_s, n_r = mode.n_sliding, mode.n_rolling
    if n_s:
        raise ValueError(f"required_friction needs an all-rolling mode, got {mode}")

    def ok(mu: float) -> bool:
        return (
            solve_forces_closed_form(GA, friction_matrix(n_s, n_r, mu), -go, n_s, n_r)[1]
            == FORCE_OK
        )

    if not ok(mu_max):
        return math.inf
    lo, hi = 0.0, mu_max
    if ok(0.0):
        return 0.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


def _finger_solutions(
    task: TaskParams, finger: int, n_points: int, s_margin: float, clearance: float
) -> list[np.ndarray]:
    p = task.packed()
    a, b = task.semi_axes
    cx, cz, phi = task.q_start
    cp, sp = math.cos(phi), math.sin(phi)
    O = task.finger_bases[finger]
    l1 = l2 = task.link_length
    r = task.link_radius
    out = []
    C = np.zeros(N_FIELDS)
    for psi in np.linspace(0.0, 2 * math.pi, n_points, endpoint=False):
        eb = np.array([a * math.cos(psi), b * math.sin(psi)])
        nb = np.array([math.cos(psi) / a, math.sin(psi) / b])
        nb /= np.linalg.norm(nb)
        E = np.array([cx + cp * eb[0] - sp * eb[1], cz + sp * eb[0] + cp * eb[1]])
        n = np.array([cp * nb[0] - sp * nb[1], sp * nb[0] + cp * nb[1]])
        if -n[1] >= 0.0:  # inward normal N = -n must point toward the palm (N_z < 0)
            continue
        A = E + r * n
        for sign in (1.0, -1.0):
            u2 = sign * np.array([-n[1], n[0]])
            d = A - O
            du = d @ u2
            disc = du * du - d @ d + l1 * l1
            if disc < 0.0:
                continue
            for s in (du - math.sqrt(disc), du + math.sqrt(disc)):
                if not s_margin <= s <= l2 - s_margin:
                    continue
                K = A - s * u2
                t1 = math.atan2(K[1] - O[1], K[0] - O[0])
                t2 = (math.atan2(u2[1], u2[0]) - t1 + math.pi) % (2 * math.pi) - math.pi
                theta = np.zeros(4)
                theta[2 * finger : 2 * finger + 2] = t1, t2
                pts = link_points(p, theta)[2 * finger : 2 * finger + 2]
                if min(pts[0, 1, 1], pts[1, 1, 1]) <= r:  # knuckle and tip below the palm
                    continue
                k1 = 2 * finger
                contact_kinematics(
                    p, np.asarray(task.q_start), np.zeros(3), theta, np.zeros(4), k1, C
                )
                if capsule_gap(p, np.asarray(task.q_start), theta, k1, C) < clearance:
                    continue
                contact_kinematics(
                    p, np.asarray(task.q_start), np.zeros(3), theta, np.zeros(4), k1 + 1, C
                )
                if abs(C[CF_GAP]) > 1e-9 or abs(C[CF_S] - s) > 1e-9:
                    continue  # tangency on the other side of the link: not this contact
                out.append(theta[2 * finger : 2 * finger + 2].copy())
    return out


def _segments_cross(p0, p1, q0, q1, min_dist) -> bool:
    def dist(a, b, c):
        ab = b - a
        t = np.clip((c - a) @ ab / (ab @ ab), 0.0, 1.0)
        return np.linalg.norm(a + t * ab - c)

    def intersect(a, b, c, d):
        def orient(x, y, z):
            return np.sign((y[0] - x[0]) * (z[1] - x[1]) - (y[1] - x[1]) * (z[0] - x[0]))

        return orient(a, b, c) != orient(a, b, d) and orient(c, d, a) != orient(c, d, b)

    if intersect(p0, p1, q0, q1):
        return True
    return min(dist(p0, p1, q0), dist(p0, p1, q1), dist(q0, q1, p0), dist(q0, q1, p1)) < min_dist


#: Largest ``n_points`` of :func:`initial_grasp` (one candidate per 0.25 deg of the outline).
MAX_POINTS = 1440


def _check_options(n_points, s_margin, clearance, friction_margin, reach_dt, task) -> None:
    """One-line ``ValueError`` for an option of :func:`initial_grasp` outside its range."""
    if not isinstance(task, TaskParams):
        raise ValueError(f"task must be a TaskParams, got {type(task).__name__}")
    if isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer)):
        raise ValueError(f"n_points must be an integer in [8, {MAX_POINTS}], got {n_points!r}")
    if not 8 <= n_points <= MAX_POINTS:
        raise ValueError(f"n_points must be in [8, {MAX_POINTS}], got {n_points!r}")
    half = 0.5 * task.link_length
    checks = (
        ("s_margin", s_margin, 0.0, half, f"[0, link_length / 2 = {half:g}) m", True),
        (
            "clearance",
            clearance,
            0.0,
            task.link_length,
            f"[0, link_length = {task.link_length:g}] m",
            False,
        ),
        ("friction_margin", friction_margin, 0.0, 10.0, "[0, 10]", False),
        ("reach_dt", reach_dt, 1e-4, 1.0, "[1e-4, 1] s", False),
    )
    for name, value, lo, hi, text, hi_open in checks:
        if value is None:  # reach_dt is not an option of admissible_grasps
            continue
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a real number in {text}, got {value!r}") from None
        if not (math.isfinite(v) and lo <= v and (v < hi if hi_open else v <= hi)):
            raise ValueError(f"{name} must be in {text}, got {value!r}")


@dataclass(frozen=True)
class GraspCandidate:
    """An admissible initial grasp (steps 1-4 of the module docstring), before the choice.

    Attributes:
        theta: Joint angles [rad], shape (4,).
        static_torque: Joint torques holding the object at rest (min-norm forces, eq. 32).
        static_cost: ``tau^T tau`` of those torques (the ranking key of step 5).
        contact_points: Contact points of the two distal links in the hand frame, shape (2, 2).
        contact_positions: Contact positions along the distal links from the knuckles [m].
    """

    theta: np.ndarray
    static_torque: np.ndarray
    static_cost: float
    contact_points: np.ndarray
    contact_positions: np.ndarray


@functools.lru_cache(maxsize=64)
def admissible_grasps(
    task: TaskParams,
    n_points: int = 360,
    s_margin: float = 0.02,
    clearance: float = 0.005,
    friction_margin: float = 0.25,
) -> tuple[GraspCandidate, ...]:
    """Every admissible initial grasp of ``task`` (steps 1-4), ranked by static torque.

    The arguments are those of :func:`initial_grasp`, which chooses among these candidates
    (step 5). Ties of the static torque keep the enumeration order.

    Raises:
        ValueError: when no admissible grasp exists for the task (with the counts that failed),
            or for an option outside its range (``n_points`` in [8, :data:`MAX_POINTS`],
            ``s_margin`` in [0, link_length / 2), ``clearance`` in [0, link_length],
            ``friction_margin`` in [0, 10], ``reach_dt`` in [1e-4, 1] s).
    """
    _check_options(n_points, s_margin, clearance, friction_margin, None, task)
    if tuple(task.initial_contacts) != (1, 3):
        raise ValueError(
            f"initial_grasp derives second-link grasps; task.initial_contacts is "
            f"{task.initial_contacts}, expected (1, 3)"
        )
    sols = [_finger_solutions(task, f, n_points, s_margin, clearance) for f in (0, 1)]
    mode = ContactMode("-R-R")
    mu_limit = _link_mu(task) / (1.0 + friction_margin)  # per link, step 4
    settings = SolverSettings().vector()
    ranked = []
    for th1, th2 in itertools.product(*sols):
        theta = np.concatenate([th1, th2])
        p = task.packed()
        pts = link_points(p, theta)
        if any(
            _segments_cross(pts[i, 0], pts[i, 1], pts[j, 0], pts[j, 1], 2 * task.link_radius)
            for i in (0, 1)
            for j in (2, 3)
        ):
            continue
        p, C, GA, JA, GAmu, JAmu, Mo, go = _static_terms(task, theta, mode)
        # eq. 32 at rest is feasible with each link's friction reduced by the margin (with one mu
        # for every link: mu_required <= mu / (1 + friction_margin))
        B_limit = mode_friction_matrix(mode.codes, mu_limit)
        if solve_forces_closed_form(GA, B_limit, -go, 0, 2)[1] != FORCE_OK:
            continue
        Ma, ga = hand_dynamics(p, theta, np.zeros(4))
        code, _, _ = condition_checks(GA, JA, GAmu, JAmu, Ma, Mo, settings)
        if code != 0:
            continue
        B = mode_friction_matrix(mode.codes, _link_mu(task))
        f, status, _ = solve_forces_closed_form(GAmu, B, -go, 0, 2)
        if status != FORCE_OK:
            continue
        tau = ga + JAmu.T @ f
        ranked.append((float(tau @ tau), len(ranked), theta, tau, C.copy()))
    if not ranked:
        limit = (
            f"mu_required <= {mu_limit[0]:.3g}"
            if task.link_mu is None
            else "the links' friction " + ", ".join(f"{v:.3g}" for v in mu_limit)
        )
        raise ValueError(
            f"no admissible initial grasp for this task: {len(sols[0])} and {len(sols[1])} "
            f"single-finger solutions, none of whose pairs holds the object with {limit}"
        )
    ranked.sort(key=lambda c: (c[0], c[1]))
    return tuple(
        GraspCandidate(
            theta=theta,
            static_torque=np.asarray(tau).copy(),
            static_cost=cost,
            contact_points=np.array([C[1, :2], C[3, :2]]),
            contact_positions=np.array([C[1, CF_S], C[3, CF_S]]),
        )
        for cost, _, theta, tau, C in ranked
    )


@functools.lru_cache(maxsize=64)
def initial_grasp(
    task: TaskParams,
    n_points: int = 360,
    s_margin: float = 0.02,
    clearance: float = 0.005,
    friction_margin: float = 0.25,
    reach_dt: float = 0.005,
) -> Grasp:
    """Derive the initial grasp of ``task`` by the procedure in the module docstring.

    Args:
        task: Task parameters (uses the initial pose, geometry, masses, gravity, mu).
        n_points: Number of candidate contact points per finger on the ellipse.
        s_margin: Minimum distance of a contact from either end of the distal link [m].
        clearance: Minimum capsule distance of a proximal link from the object [m].
        friction_margin: Required ``mu / mu_required - 1`` (with ``link_mu``: eq. 32 at rest
            must hold with every link's coefficient divided by ``1 + friction_margin``).
        reach_dt: Time step of the all-rolling plans that rank the candidates (step 5); coarser
            than the task's for speed (RK4 is accurate enough to tell how far a plan gets), at
            most ``t_goal / 10`` (so at most ``t_goal / task.dt`` steps, bounded by
            :data:`wag_gym.task.MAX_STEPS`).

    Returns:
        The chosen :class:`Grasp`.

    Raises:
        ValueError: when no admissible grasp exists for the task (with the counts that failed),
            or for an option outside its range (see :func:`admissible_grasps`; ``reach_dt`` in
            [1e-4, 1] s).
    """
    _check_options(n_points, s_margin, clearance, friction_margin, reach_dt, task)
    ranked = admissible_grasps(task, n_points, s_margin, clearance, friction_margin)
    mode = ContactMode("-R-R")
    best, best_reach = None, -1.0
    # never finer than the task's step, never coarser than the task admits (t_goal / 10)
    coarse = task.replace(dt=max(task.dt, min(reach_dt, task.t_goal / 10)))
    for cand in ranked:
        plan = solve_segment(coarse, mode, 0.0, task.t_goal, cand.theta)
        reach = task.t_goal if plan.feasible else float(plan.failure.time)
        if reach > best_reach + 1e-9:
            best, best_reach = cand, reach
        if plan.feasible:
            break
    theta = best.theta
    p = task.packed()
    q = np.asarray(task.q_start)
    clear = []
    for k in (0, 2):
        rec = np.zeros(N_FIELDS)
        contact_kinematics(p, q, np.zeros(3), theta, np.zeros(4), k, rec)
        clear.append(capsule_gap(p, q, theta, k, rec))
    return Grasp(
        theta=theta.copy(),
        contact_points=best.contact_points.copy(),
        contact_positions=best.contact_positions.copy(),
        mu_required=required_friction(task, theta, mode),
        static_torque=best.static_torque.copy(),
        clearances=np.array(clear),
        n_candidates=len(ranked),
        rolling_reach=best_reach,
    )
