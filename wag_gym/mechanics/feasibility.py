"""A contact mode at one instant: its matrices and the feasibility conditions (22)-(28).

This is the Python-facing view of the kernels that the inverse problem runs in its inner loop;
the environment's action masks and the planners call :func:`check_feasibility`.

>>> import numpy as np
>>> from wag_gym import DEFAULT_TASK, initial_grasp
>>> theta = initial_grasp(DEFAULT_TASK).theta
>>> check_feasibility(DEFAULT_TASK, DEFAULT_TASK.q_start, theta, "-R-R").feasible
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wag_gym.mechanics.assembly import assemble, friction_matrix, lcp_matrix
from wag_gym.mechanics.contact import (
    CF_GAP,
    CF_GN,
    CF_GT,
    CF_JN,
    CF_JT,
    CF_S,
    N_FIELDS,
    contact_kinematics,
)
from wag_gym.mechanics.forces import (
    FORCE_FRICTION,
    FORCE_OK,
    FORCE_TENSILE,
    solve_forces_closed_form,
)
from wag_gym.mechanics.hand import hand_dynamics
from wag_gym.mechanics.instant import (
    condition_checks,
    counting_condition,
    joint_acceleration,
    slip_direction,
)
from wag_gym.mechanics.inverse import SolverSettings, _check_state, describe_condition
from wag_gym.mechanics.kernel import FAIL_FRICTION, FAIL_QP, FAIL_TENSILE
from wag_gym.modes import ContactMode
from wag_gym.task import TaskParams

__all__ = ["ModeMatrices", "mode_matrices", "FeasibilityReport", "check_feasibility"]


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


def _state(task, q, theta, q_dot, theta_dot):
    q = _check_state("q", q, 3)
    theta = _check_state("theta", theta, 4)
    q_dot = np.zeros(3) if q_dot is None else _check_state("q_dot", q_dot, 3)
    theta_dot = np.zeros(4) if theta_dot is None else _check_state("theta_dot", theta_dot, 4)
    return q, theta, q_dot, theta_dot


def _impending_slip(task, mode, q, theta, q_dot, theta_dot, q_ddot, settings):
    """Sliding directions by the rule of ``slip_direction``; at rest, along the nominal motion."""
    p = task.packed()
    C = np.zeros((4, N_FIELDS))
    s = settings.vector()
    qdd_next = q_ddot
    if not np.any(q_ddot):
        # at a switch the next segment accelerates along the straight nominal line (eq. 29-30)
        qdd_next = np.asarray(task.q_goal) - np.asarray(task.q_start)
    thdd, _ = joint_acceleration(p, mode.codes, q, q_dot, q_ddot, theta, theta_dot, C, s)
    GA, JA, *_ = assemble(mode.codes, C, np.ones(4), task.mu)
    slip = np.zeros(4)
    for k in mode.contacts:
        if mode.text[k] == "S":
            slip[k] = slip_direction(k, C, q_ddot, thdd, qdd_next, JA, GA, 0.0, s)
    return slip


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
    q, theta, q_dot, theta_dot = _state(task, q, theta, q_dot, theta_dot)
    q_ddot = np.zeros(3) if q_ddot is None else _check_state("q_ddot", q_ddot, 3)
    auto_slip = _impending_slip(task, mode, q, theta, q_dot, theta_dot, q_ddot, settings)
    slip = auto_slip if slip is None else np.asarray(slip, dtype=float)
    p = task.packed()
    C = np.zeros((4, N_FIELDS))
    for k in range(4):
        contact_kinematics(p, q, q_dot, theta, theta_dot, k, C[k])
    GA, JA, GAmu, JAmu, *_ = assemble(mode.codes, C, slip, task.mu)
    Ma, _ = hand_dynamics(p, theta, theta_dot)
    Mo = np.array([task.object_mass, task.object_mass, task.object_inertia])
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
        B_mu=friction_matrix(mode.n_sliding, mode.n_rolling, task.mu),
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
    ``q_ddot = 0``): the first instant of the segment the mode would start.

    Returns:
        A :class:`FeasibilityReport` naming the first failed condition and its numbers.
    """
    mode = ContactMode.parse(mode)
    settings = settings or SolverSettings()
    counts = (mode.n_rolling, mode.n_sliding, 2 * mode.n_rolling + mode.n_sliding)
    code = counting_condition(mode.codes)
    if code:
        nan = float("nan")
        return FeasibilityReport(
            False, code, describe_condition(code), counts, (nan, nan, nan, nan), nan
        )
    mm = mode_matrices(task, q, theta, mode, q_dot, theta_dot, q_ddot, settings=settings)
    _, theta, _, theta_dot = _state(task, q, theta, q_dot, theta_dot)
    Ma, _ = hand_dynamics(task.packed(), theta, theta_dot)
    Mo = np.array([task.object_mass, task.object_mass, task.object_inertia])
    code, sv, minor = condition_checks(
        mm.G_A, mm.J_A, mm.G_Amu, mm.J_Amu, Ma, Mo, settings.vector()
    )
    if code == 0 and forces:
        qdd = np.zeros(3) if q_ddot is None else _check_state("q_ddot", q_ddot, 3)
        go = np.array([task.object_mass * task.gravity[0], task.object_mass * task.gravity[1], 0.0])
        _, status, _ = solve_forces_closed_form(
            mm.G_Amu, mm.B_mu, Mo * qdd - go, mode.n_sliding, mode.n_rolling
        )
        code = {FORCE_OK: 0, FORCE_TENSILE: FAIL_TENSILE, FORCE_FRICTION: FAIL_FRICTION}.get(
            int(status), FAIL_QP
        )
    return FeasibilityReport(
        code == 0,
        int(code),
        "feasible" if code == 0 else describe_condition(code),
        counts,
        tuple(float(v) for v in sv),
        float(minor),
    )
