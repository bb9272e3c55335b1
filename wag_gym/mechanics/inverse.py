"""The inverse problem of section 4.3 on a segment and on a whole plan (eq. 19, 29-33, 13, 31).

Given a contact mode and the hand state at ``t_j``, the object follows the rest-to-rest segment
of eq. 29-30 and at every instant (time step ``task.dt``):

1. the joint acceleration follows from eq. 33
   (:func:`~wag_gym.mechanics.instant.joint_acceleration`,
   with Baumgarte stabilisation of the contact rows and null-space damping);
2. the sliding velocities from eq. 19 and their directions (eq. 10, defined at rest by
   :func:`~wag_gym.mechanics.instant.slip_direction`);
3. the conditions (22)-(28) are checked;
4. the contact forces from the minimum-norm QP of eq. 32;
5. the joint torques from eq. 13, ``tau = M_a theta_dd + g_a + J_Amu^T f_A``;
6. ``theta, theta_dot`` advance by one classical Runge-Kutta (RK4) step (the joint acceleration
   at the intermediate states is re-solved with eq. 33).

The cost is eq. 31 with ``P = tau^T tau``, integrated by Simpson's rule on each segment.

Contact events: after every step, each link not in contact is tested against the object
(capsule-ellipse distance). A link that touches (distance <= 0) joins the mode: sliding when its
relative tangential velocity is at least ``slip_v_eps``, else rolling (the paper's "contacts never
break" hybrid view), the counting conditions are re-checked, and the joint velocities get the
smallest change that satisfies the new contact rows (an inelastic touch of the finger; the
object's motion is prescribed). The segment fails if the new mode violates (22)-(23); the checks
(24)-(28) and the QP then run on the new mode from the next instant on. Every event is recorded.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import simpson

from wag_gym.failures import FailureCode, describe_failure
from wag_gym.mechanics.instant import N_SETTINGS
from wag_gym.mechanics.kernel import (
    EV_CHAR,
    EV_CODE,
    EV_DTHETA,
    EV_LINK,
    EV_PENETRATION,
    EV_TIME,
    EV_VN,
    EV_VT,
    segment_kernel,
)
from wag_gym.mechanics.reference import segment_reference
from wag_gym.modes import ContactMode
from wag_gym.task import MAX_STEPS, TaskParams
from wag_gym.trajectory import nominal_pose

__all__ = [
    "SolverSettings",
    "Failure",
    "ContactEvent",
    "PlanResult",
    "solve_segment",
    "segment_cost",
    "concatenate_results",
    "check_state",
]


@dataclass(frozen=True)
class SolverSettings:
    """Numerical settings of the inverse problem.

    Attributes:
        baumgarte: Rate ``lam`` [1/s] of the constraint stabilisation ``v_dot = -2 lam v -
            lam^2 gap`` on the contact rows.
        null_damping: Damping rate [1/s] of the null-space joint motion of a redundant mode.
        slip_v_eps: Below this relative tangential speed [m/s] the sliding direction is taken
            from the previous instant or the impending slip.
        slip_a_eps: Below this relative tangential acceleration [m/s^2] the impending slip is
            found by a one-step look-ahead.
        rank_tol: Relative tolerance of the rank conditions (24)-(27) on singular values.
        gap_tol: A contact's gap beyond +-gap_tol [m] fails the segment (penetration or
            separation).
    """

    baumgarte: float = 50.0
    null_damping: float = 20.0
    slip_v_eps: float = 1e-6
    slip_a_eps: float = 1e-6
    rank_tol: float = 1e-6
    gap_tol: float = 1e-3

    def vector(self) -> np.ndarray:
        v = np.array([getattr(self, f.name) for f in dataclasses.fields(self)], dtype=float)
        assert v.shape == (N_SETTINGS,)
        if not np.all(np.isfinite(v)) or np.any(v < 0):
            raise ValueError(f"solver settings must be finite and >= 0, got {self}")
        return v


@dataclass(frozen=True)
class Failure:
    """The first failure of a plan.

    Attributes:
        time: When it happened [s].
        segment: Index of the segment.
        link: The link concerned, or None.
        code: The :class:`~wag_gym.failures.FailureCode` (an equation number 22-28 or a
            named failure 101-110).
        condition: Its description.
        value: The number that failed it (gap, position along the link, ...), when there is one.
    """

    time: float
    segment: int
    link: int | None
    code: FailureCode
    condition: str
    value: float | None = None

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class ContactEvent:
    """A link that was not in contact touched the object.

    Attributes:
        time: When [s].
        segment: Index of the segment.
        link: The link (0..3).
        joined_as: ``"S"`` or ``"R"``.
        mode_after: The mode after the link joined.
        penetration: Depth [m] at detection (at most one step's approach).
        normal_velocity: Relative normal velocity at the touch [m/s] (negative: approaching).
        tangential_velocity: Relative tangential velocity at the touch [m/s].
        joint_velocity_jump: Norm of the joint-velocity change of the inelastic touch [rad/s].
        admissible: Whether the new mode passed the counting conditions.
    """

    time: float
    segment: int
    link: int
    joined_as: str
    mode_after: str
    penetration: float
    normal_velocity: float
    tangential_velocity: float
    joint_velocity_jump: float
    admissible: bool

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


_ARRAYS = (
    "t",
    "q",
    "q_dot",
    "q_ddot",
    "theta",
    "theta_dot",
    "theta_ddot",
    "tau",
    "f_n",
    "f_t",
    "slip_velocity",
    "gap",
    "contact_position",
    "ellipse_angle",
    "smallest_singular_values",
    "min_principal_minor",
)


@dataclass
class PlanResult:
    """Per-instant arrays and the verdict of a plan (one or more segments).

    Arrays have one row per instant; at a switching time both the end of one segment and the
    start of the next are kept (their modes, forces and torques differ). Per-link arrays are
    indexed by link 0..3 and hold 0 (forces) or NaN (positions) for links not in contact.

    Attributes:
        t: Time [s], shape (n,).
        q, q_dot, q_ddot: Object pose, velocity, acceleration, shape (n, 3).
        theta, theta_dot, theta_ddot: Joint angles, velocities, accelerations, shape (n, 4).
        tau: Joint torques [N m], shape (n, 4).
        f_n, f_t: Normal and tangential contact force on the object per link [N], (n, 4).
        slip_velocity: Relative tangential velocity per link [m/s] (eq. 19), (n, 4).
        gap: Signed surface distance per link [m] (capsule distance for links not in contact).
        contact_position: Position of the contact along each link from its joint [m].
        ellipse_angle: Angle of the contact normal in the object frame (position on the
            ellipse) [rad].
        smallest_singular_values: Of ``(J_A, J_Amu, G_A, G_Amu)``, (n, 4).
        min_principal_minor: Smallest scaled principal minor of ``A`` (eq. 28), (n,).
        modes: Canonical mode string per instant.
        segment: Segment index per instant.
        feasible: Whether every instant of every segment passed.
        cost: ``f_cost`` of eq. 31 over what was computed [N^2 m^2 s].
        segment_costs: Cost of each computed segment.
        failure: The first failure, or None.
        events: Contact events in order.
        switch_times: The switching times of the plan.
        mode_sequence: The modes requested per segment.
    """

    t: np.ndarray
    q: np.ndarray
    q_dot: np.ndarray
    q_ddot: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    theta_ddot: np.ndarray
    tau: np.ndarray
    f_n: np.ndarray
    f_t: np.ndarray
    slip_velocity: np.ndarray
    gap: np.ndarray
    contact_position: np.ndarray
    ellipse_angle: np.ndarray
    smallest_singular_values: np.ndarray
    min_principal_minor: np.ndarray
    modes: list[str]
    segment: np.ndarray
    feasible: bool
    cost: float
    segment_costs: list[float]
    failure: Failure | None
    events: list[ContactEvent] = field(default_factory=list)
    switch_times: tuple[float, ...] = ()
    mode_sequence: tuple[str, ...] = ()

    @property
    def final_theta(self) -> np.ndarray:
        return self.theta[-1].copy()

    @property
    def final_modes(self) -> str:
        return self.modes[-1]

    def summary(self) -> dict:
        """A JSON-serialisable summary: feasible, cost, first failure, events."""
        return {
            "feasible": self.feasible,
            "cost": self.cost,
            "segment_costs": self.segment_costs,
            "modes": list(self.mode_sequence),
            "switch_times": list(self.switch_times),
            "failure": None if self.failure is None else self.failure.as_dict(),
            "events": [e.as_dict() for e in self.events],
            "final_mode": self.modes[-1] if self.modes else None,
            "final_pose": self.q[-1].tolist() if len(self.t) else None,
        }


def segment_cost(t: np.ndarray, tau: np.ndarray) -> float:
    """``int tau^T tau dt`` over one segment (eq. 31 with ``P = tau^T tau``), Simpson's rule."""
    if len(t) < 2:
        return 0.0
    return float(simpson(np.einsum("ij,ij->i", tau, tau), x=t))


def check_state(name: str, value, size: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def solve_segment(
    task: TaskParams,
    mode: ContactMode | str,
    t_start: float,
    t_end: float,
    theta: np.ndarray,
    theta_dot: np.ndarray | None = None,
    settings: SolverSettings | None = None,
    q_start: np.ndarray | None = None,
    q_end: np.ndarray | None = None,
    segment_index: int = 0,
    engine: str = "compiled",
    solver: str = "daqp",
) -> PlanResult:
    """Solve the inverse problem on ``[t_start, t_end]`` for one mode.

    Args:
        task: Task parameters.
        mode: The contact mode at ``t_start`` (contact events may extend it).
        t_start: Segment start ``t_j`` [s].
        t_end: Segment end ``t_j+1`` [s], > ``t_start``.
        theta: Joint angles at ``t_start``.
        theta_dot: Joint velocities at ``t_start`` (default zero: at rest, eq. 30).
        settings: Solver settings.
        q_start, q_end: Segment end poses; default the nominal trajectory at the two times
            (eq. 29).
        segment_index: Recorded in the result.
        engine: ``"compiled"`` (the numba kernel, closed-form forces) or ``"reference"``
            (numpy + qpsolvers, :mod:`wag_gym.mechanics.reference`; stops at a contact event).
        solver: qpsolvers solver of the reference engine.

    Returns:
        The segment's :class:`PlanResult`.
    """
    mode = ContactMode.parse(mode)
    settings = settings or SolverSettings()
    t_start = float(t_start)
    t_end = float(t_end)
    if not (math.isfinite(t_start) and math.isfinite(t_end)) or t_end <= t_start:
        raise ValueError(f"segment times must be finite with t1 > t0, got t0={t_start}, t1={t_end}")
    theta = check_state("theta", theta, 4)
    theta_dot = np.zeros(4) if theta_dot is None else check_state("theta_dot", theta_dot, 4)
    qa = check_state(
        "q_start",
        nominal_pose(task.q_start, task.q_goal, task.t_goal, t_start)
        if q_start is None
        else q_start,
        3,
    )
    qb = check_state(
        "q_end",
        nominal_pose(task.q_start, task.q_goal, task.t_goal, t_end) if q_end is None else q_end,
        3,
    )
    n_steps = max(2, int(round((t_end - t_start) / task.dt)))
    if n_steps > MAX_STEPS:
        raise ValueError(
            f"segment [{t_start}, {t_end}] s has {n_steps} steps of dt={task.dt} s; at most "
            f"{MAX_STEPS} are solved (a task admits no longer segment)"
        )
    args = (
        task.packed(),
        mode.codes,
        qa,
        qb,
        t_start,
        t_end,
        theta,
        theta_dot,
        n_steps,
        settings.vector(),
    )
    if engine == "compiled":
        out = segment_kernel(*args)
    elif engine == "reference":
        out = segment_reference(*args, solver=solver)
    else:
        raise ValueError(f"engine must be 'compiled' or 'reference', got {engine!r}")
    return _segment_result(out, mode, segment_index)


def _mode_strings(codes: np.ndarray) -> list[str]:
    """Canonical mode string per instant; the codes change only at contact events."""
    n = len(codes)
    if n == 0:
        return []
    starts = [0, *(np.nonzero(np.any(np.diff(codes, axis=0) != 0, axis=1))[0] + 1), n]
    out: list[str] = []
    for a, b in zip(starts, starts[1:]):
        out.extend([str(ContactMode.from_codes(codes[a]))] * (b - a))
    return out


def _mode_after(mode: ContactMode, events: np.ndarray) -> np.ndarray:
    codes = mode.codes
    for e in events:
        codes[int(e[EV_LINK])] = int(e[EV_CHAR])
    return codes


def _segment_result(out, mode: ContactMode, segment_index: int) -> PlanResult:
    """Wrap the kernel's output tuple: ``(n, <16 per-instant arrays>, MODES, fail, events, n)``."""
    n, MODES, fail, events, n_events = out[0], out[17], out[18], out[19], out[20]
    arrays = {k: v[:n].copy() for k, v in zip(_ARRAYS, out[1:17], strict=True)}
    modes = _mode_strings(MODES[:n])
    evs = []
    for e in events[:n_events]:
        link = int(e[EV_LINK])
        char = "R" if int(e[EV_CHAR]) == 1 else "S"
        evs.append(
            ContactEvent(
                time=float(e[EV_TIME]),
                segment=segment_index,
                link=link,
                joined_as=char,
                mode_after=str(ContactMode.from_codes(_mode_after(mode, events[: len(evs) + 1]))),
                penetration=float(e[EV_PENETRATION]),
                normal_velocity=float(e[EV_VN]),
                tangential_velocity=float(e[EV_VT]),
                joint_velocity_jump=float(e[EV_DTHETA]),
                admissible=int(e[EV_CODE]) == 0,
            )
        )
    failure = None
    if fail[0] != 0:
        failure = Failure(
            time=float(fail[1]),
            segment=segment_index,
            link=None if fail[2] < 0 else int(fail[2]),
            code=FailureCode(int(fail[0])),
            condition=describe_failure(int(fail[0])),
            value=None if fail[3] == 0.0 else float(fail[3]),
        )
        if evs and not evs[-1].admissible:
            e = evs[-1]
            failure = dataclasses.replace(
                failure,
                condition=(
                    f"contact event: link {e.link} touched the object and the new mode "
                    f"{e.mode_after} violates {failure.condition}"
                ),
            )
    cost = segment_cost(arrays["t"], arrays["tau"])
    return PlanResult(
        **arrays,
        modes=modes,
        segment=np.full(n, segment_index),
        feasible=failure is None,
        cost=cost,
        segment_costs=[cost],
        failure=failure,
        events=evs,
        switch_times=(),
        mode_sequence=(str(mode),),
    )


def concatenate_results(
    parts: list[PlanResult],
    modes: tuple[str, ...] | None = None,
    switch_times: tuple[float, ...] | None = None,
) -> PlanResult:
    """Join consecutive segment results into one plan result."""
    if modes is None:
        modes = tuple(m for r in parts for m in r.mode_sequence)
    if switch_times is None:
        switch_times = tuple(float(r.t[0]) for r in parts[1:])
    arrays = {k: np.concatenate([getattr(r, k) for r in parts]) for k in _ARRAYS}
    failure = next((r.failure for r in parts if r.failure is not None), None)
    costs = [c for r in parts for c in r.segment_costs]
    return PlanResult(
        **arrays,
        modes=[m for r in parts for m in r.modes],
        segment=np.concatenate([r.segment for r in parts]),
        feasible=failure is None and len(parts) == len(modes),
        cost=float(sum(costs)),
        segment_costs=costs,
        failure=failure,
        events=[e for r in parts for e in r.events],
        switch_times=switch_times,
        mode_sequence=modes,
    )
