"""A contact mode at one instant: its matrices and the feasibility conditions (22)-(28).

This is the Python-facing view of the kernels that the inverse problem runs in its inner loop.
:func:`check_feasibility` reports the verdict for one mode, :func:`check_feasibility_batch` the
verdicts of several modes at one state (the environment's action masks); both run the compiled
:func:`mode_verdicts`, which computes the state's contact records and hand inertia once and then
:func:`mode_verdict` per mode. :func:`mode_matrices` gives the matrices themselves.

>>> import numpy as np
>>> from wag_gym import DEFAULT_TASK, initial_grasp
>>> theta = initial_grasp(DEFAULT_TASK).theta
>>> check_feasibility(DEFAULT_TASK, DEFAULT_TASK.q_start, theta, "-R-R").feasible
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from wag_gym.failures import describe_failure
from wag_gym.mechanics.assembly import assemble, lcp_matrix, mode_friction_matrix, row_layout
from wag_gym.mechanics.contact import (
    CF_GAP,
    CF_GN,
    CF_GT,
    CF_JN,
    CF_JT,
    CF_S,
    contact_records,
)
from wag_gym.mechanics.forces import solve_forces_closed_form
from wag_gym.mechanics.hand import hand_dynamics
from wag_gym.mechanics.instant import condition_checks, counting_condition, impending_slip
from wag_gym.mechanics.inverse import SolverSettings, check_state
from wag_gym.mechanics.kernel import FAIL_QP, force_failure_code, object_terms
from wag_gym.modes import ContactMode
from wag_gym.task import P_MU, TaskParams

__all__ = [
    "ModeMatrices",
    "mode_matrices",
    "FeasibilityReport",
    "check_feasibility",
    "check_feasibility_batch",
    "mode_verdict",
    "mode_verdicts",
]


@dataclass(frozen=True)
class ModeMatrices:
    """Matrices of a mode at an instant (planar: ``m = n_S + 2 n_R`` force components).

    Attributes:
        mode: The mode.
        G_N, G_T: Per link, the wrench columns (3,) of the normal and tangential directions.
        J_N, J_T: Per link, the Jacobian rows (4,).
        G_A, J_A: Eq. 18 (shapes (3, m), (m, 4)).
        G_Amu, J_Amu: Eq. 12-13 with the sliding substitution (eq. 9-11).
        B_mu: Eq. 7 (sign of ``U_R`` corrected, see :mod:`wag_gym.mechanics.assembly`).
        A: The LCP matrix of eq. 21.
        slip: Sliding direction per link used for ``U_TS`` (eq. 10).
        gaps: Gap per link [m]; contact_positions: position of the contact along each link [m].
    """

    mode: ContactMode
    G_N: np.ndarray
    G_T: np.ndarray
    J_N: np.ndarray
    J_T: np.ndarray
    G_A: np.ndarray
    J_A: np.ndarray
    G_Amu: np.ndarray
    J_Amu: np.ndarray
    B_mu: np.ndarray
    A: np.ndarray
    slip: np.ndarray
    gaps: np.ndarray
    contact_positions: np.ndarray


def _state(task, q, theta, q_dot, theta_dot, q_ddot):
    """Validated state arrays (velocities and acceleration default to rest)."""
    q = check_state("q", q, 3)
    theta = check_state("theta", theta, 4)
    q_dot = np.zeros(3) if q_dot is None else check_state("q_dot", q_dot, 3)
    theta_dot = np.zeros(4) if theta_dot is None else check_state("theta_dot", theta_dot, 4)
    q_ddot = np.zeros(3) if q_ddot is None else check_state("q_ddot", q_ddot, 3)
    return q, theta, q_dot, theta_dot, q_ddot


def _rest_direction(task):
    """Look-ahead object acceleration at rest for :func:`impending_slip` (eq. 29-30)."""
    return np.asarray(task.q_goal, dtype=float) - np.asarray(task.q_start, dtype=float)


def mode_matrices(
    task: TaskParams,
    q,
    theta,
    mode,
    q_dot=None,
    theta_dot=None,
    q_ddot=None,
    slip=None,
    settings: SolverSettings | None = None,
) -> ModeMatrices:
    """All matrices of ``mode`` at the state ``(q, theta, q_dot, theta_dot)``.

    Args:
        task: Task parameters.
        q: Object pose; theta: joint angles; q_dot, theta_dot: velocities (default rest).
        mode: Contact mode (string or :class:`ContactMode`).
        q_ddot: Object acceleration, used for the sliding direction at rest (default 0: the
            direction of the impending slip along the nominal trajectory).
        slip: Sliding directions per link (+-1) overriding the rule.
        settings: Solver settings.
    """
    mode = ContactMode.parse(mode)
    settings = settings or SolverSettings()
    q, theta, q_dot, theta_dot, q_ddot = _state(task, q, theta, q_dot, theta_dot, q_ddot)
    p = task.packed()
    C = contact_records(p, q, q_dot, theta, theta_dot)
    if slip is None:
        rest = _rest_direction(task)
        slip = impending_slip(mode.codes, C, q_ddot, theta_dot, rest, settings.vector())
    else:
        slip = np.asarray(slip, dtype=float)
    mu = p[P_MU : P_MU + 4]  # per link (docs/modeling.md §4)
    GA, JA, GAmu, JAmu, *_ = assemble(mode.codes, C, slip, mu)
    Ma, _ = hand_dynamics(p, theta, theta_dot)
    Mo, _ = object_terms(p)
    return ModeMatrices(
        mode=mode,
        G_N=C[:, CF_GN : CF_GN + 3].copy(),
        G_T=C[:, CF_GT : CF_GT + 3].copy(),
        J_N=C[:, CF_JN : CF_JN + 4].copy(),
        J_T=C[:, CF_JT : CF_JT + 4].copy(),
        G_A=GA,
        J_A=JA,
        G_Amu=GAmu,
        J_Amu=JAmu,
        B_mu=mode_friction_matrix(mode.codes, mu),
        A=lcp_matrix(GA, JA, GAmu, JAmu, Mo, Ma),
        slip=slip,
        gaps=C[:, CF_GAP].copy(),
        contact_positions=C[:, CF_S].copy(),
    )


@dataclass(frozen=True)
class FeasibilityReport:
    """Verdict of (22)-(28) for a mode at a state.

    Attributes:
        feasible: Whether every condition holds.
        code: The first failed equation number (0 when feasible).
        condition: Its description ("feasible" when none failed).
        counts: ``(n_R, n_S, 2 n_R + n_S)``.
        smallest_singular_values: Of ``(J_A, J_Amu, G_A, G_Amu)``.
        min_principal_minor: Smallest scaled principal minor of ``A``.
    """

    feasible: bool
    code: int
    condition: str
    counts: tuple[int, int, int]
    smallest_singular_values: tuple[float, float, float, float]
    min_principal_minor: float

    def __bool__(self) -> bool:
        return self.feasible


@njit(cache=True, error_model="numpy")
def mode_verdict(p, codes, C, Ma, qdd, thetad, rest_direction, settings, forces):
    """The verdict of (22)-(28), and optionally of eq. 32, for one mode at a state.

    The counting conditions (22)-(23) (:func:`counting_condition`); the sliding directions of
    eq. 10 (:func:`impending_slip`); the mode matrices of eq. 18 and eq. 12-13
    (:func:`assemble`); the rank conditions (24)-(27) and the P-matrix condition (28) on the LCP
    matrix of eq. 21 (:func:`condition_checks`); with ``forces``, the minimum-norm force problem
    of eq. 32 with the right-hand side ``M_o q_ddot - g_o`` (:func:`solve_forces_closed_form`).
    Every contact uses its own link's friction coefficient (``P_MU``, per link): in ``U_TS`` of
    a sliding contact (eq. 9-11) and in the pyramid rows (eq. 4-5) of a rolling one.

    Args:
        p: Packed task parameters.
        codes: Mode codes per link, shape (4,).
        C: Contact records of all four links at the state (:func:`contact_records`).
        Ma: Hand inertia matrix at the state (eq. 2).
        qdd: Object acceleration.
        thetad: Joint velocities.
        rest_direction: Look-ahead object acceleration at rest (:func:`impending_slip`).
        settings: Solver settings vector.
        forces: Also check eq. 32 when (22)-(28) hold.

    Returns:
        ``(code, sv, minor)``: the first failed equation number or failure code (0: feasible),
        the smallest singular values of ``(J_A, J_Amu, G_A, G_Amu)`` and the smallest scaled
        principal minor of ``A``; NaN numbers when the counting conditions fail.
    """
    code = counting_condition(codes)
    if code != 0:
        return code, np.full(4, np.nan), np.nan
    mu = p[P_MU : P_MU + 4]  # per link (docs/modeling.md §4)
    slip = impending_slip(codes, C, qdd, thetad, rest_direction, settings)
    GA, JA, GAmu, JAmu, _, _, _ = assemble(codes, C, slip, mu)
    Mo, go = object_terms(p)
    code, sv, minor = condition_checks(GA, JA, GAmu, JAmu, Ma, Mo, settings)
    if code == 0 and forces:
        _, _, n_s, n_r = row_layout(codes)
        B = mode_friction_matrix(codes, mu)
        _, status, _ = solve_forces_closed_form(GAmu, B, Mo * qdd - go, n_s, n_r)
        code = force_failure_code(status, FAIL_QP)
    return code, sv, minor


@njit(cache=True, error_model="numpy")
def mode_verdicts(p, modes, q, qd, qdd, theta, thetad, rest_direction, settings, forces):
    """:func:`mode_verdict` for several modes at one state.

    The mode-independent parts, the contact kinematics of the four links (eq. 15-20) and the
    hand dynamics (eq. 2), are computed once.

    Args:
        p: Packed task parameters.
        modes: Mode codes, shape (n, 4), one mode per row.
        q, qd, qdd: Object pose, velocity and acceleration.
        theta, thetad: Joint angles and velocities.
        rest_direction: Look-ahead object acceleration at rest (:func:`impending_slip`).
        settings: Solver settings vector.
        forces: Also check eq. 32 for the modes that satisfy (22)-(28).

    Returns:
        ``(codes, sv, minors)`` of shapes (n,), (n, 4), (n,): per mode, the outputs of
        :func:`mode_verdict`.
    """
    C = contact_records(p, q, qd, theta, thetad)
    Ma, _ = hand_dynamics(p, theta, thetad)
    n = modes.shape[0]
    codes = np.zeros(n, dtype=np.int64)
    sv = np.zeros((n, 4))
    minors = np.zeros(n)
    for i in range(n):
        code, sv_i, minor = mode_verdict(
            p, modes[i], C, Ma, qdd, thetad, rest_direction, settings, forces
        )
        codes[i] = code
        sv[i] = sv_i
        minors[i] = minor
    return codes, sv, minors


def check_feasibility_batch(
    task: TaskParams,
    q,
    theta,
    modes,
    q_dot=None,
    theta_dot=None,
    q_ddot=None,
    settings: SolverSettings | None = None,
    forces: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`check_feasibility` for several modes at one state, in one compiled call.

    Args:
        task: Task parameters.
        q: Object pose; theta: joint angles; q_dot, theta_dot: velocities (default rest).
        modes: Mode codes (``NONE``, ``ROLL``, ``SLIDE`` per link), shape (n, 4).
        q_ddot: Object acceleration (default 0, at rest); settings: solver settings.
        forces: Also check eq. 32 at the state, as :func:`check_feasibility`.

    Returns:
        ``(codes, sv, minors)`` of shapes (n,), (n, 4), (n,): per mode, the
        :class:`FeasibilityReport`'s ``code``, ``smallest_singular_values`` and
        ``min_principal_minor``.

    Raises:
        ValueError: for a malformed state or mode array.
    """
    settings = settings or SolverSettings()
    q, theta, q_dot, theta_dot, q_ddot = _state(task, q, theta, q_dot, theta_dot, q_ddot)
    modes = np.asarray(modes)
    if (
        modes.ndim != 2
        or modes.shape[1] != 4
        or not np.issubdtype(modes.dtype, np.integer)
        or np.any((modes < 0) | (modes > 2))
    ):
        raise ValueError(
            f"modes must be an integer array of shape (n, 4) with codes in {{0, 1, 2}}, "
            f"got {modes.dtype} {modes.shape}"
        )
    return mode_verdicts(
        task.packed(),
        np.ascontiguousarray(modes, dtype=np.int64),
        q,
        q_dot,
        q_ddot,
        theta,
        theta_dot,
        _rest_direction(task),
        settings.vector(),
        bool(forces),
    )


def check_feasibility(
    task: TaskParams,
    q,
    theta,
    mode,
    q_dot=None,
    theta_dot=None,
    q_ddot=None,
    settings: SolverSettings | None = None,
    forces: bool = False,
) -> FeasibilityReport:
    """Check the conditions (22)-(28) for ``mode`` at a state, in the paper's order.

    The counting conditions (22)-(23) come first; a mode that fails them reports no matrices'
    numbers (NaN). Then the rank conditions (24)-(27) and the P-matrix condition (28) on the
    matrices of :func:`mode_matrices`. With ``forces=True``, also the contact-force problem of
    eq. 32 at the state (``M_o q_ddot - g_o``; at a switching time the object is at rest and
    ``q_ddot = 0``): the first instant of the segment the mode would start. The verdict is
    computed by :func:`mode_verdict`.

    Returns:
        A :class:`FeasibilityReport` naming the first failed condition and its numbers.
    """
    mode = ContactMode.parse(mode)
    counts = (mode.n_rolling, mode.n_sliding, 2 * mode.n_rolling + mode.n_sliding)
    codes, sv, minors = check_feasibility_batch(
        task, q, theta, mode.codes[None], q_dot, theta_dot, q_ddot, settings, forces
    )
    code = int(codes[0])
    return FeasibilityReport(
        code == 0,
        code,
        "feasible" if code == 0 else describe_failure(code),
        counts,
        tuple(float(v) for v in sv[0]),
        float(minors[0]),
    )
