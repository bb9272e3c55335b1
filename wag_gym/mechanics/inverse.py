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
(capsule-ellipse distance). With ``on_event="join"`` (the default, the paper's hybrid view) a
link that touches (distance <= 0) joins the mode: sliding when its
relative tangential velocity is at least ``slip_v_eps``, else rolling (the paper's "contacts never
break" hybrid view), the counting conditions are re-checked, and the joint velocities get the
smallest change that satisfies the new contact rows (an inelastic touch of the finger; the
object's motion is prescribed). The segment fails if the new mode violates (22)-(23); the checks
(24)-(28) and the QP then run on the new mode from the next instant on. Every event is recorded.

With ``on_event="stop"`` the touch is a decision point instead: the segment ends at the touch
instant (its last instant, solved in the mode before the touch), the event is recorded with
``ends_segment=True`` and the contact set after the touch (:attr:`PlanResult.contacts_after`),
and no mode is chosen for the new link. The caller continues the same object trajectory with
any mode of the new contact set: ``solve_segment(task, new_mode, t_touch, t_b, theta, theta_dot,
t_a=t_a, t_b=t_b, touch=True, ...)`` re-uses the segment polynomial on ``[t_a, t_b]`` and applies
the inelastic touch (:func:`inelastic_touch`) at its first instant; :func:`continue_segment` does
this from the stopped result alone (it carries its :class:`SegmentPolynomial`).

Decisions beyond the paper (docs/modeling.md §5): ``null_motion`` steers the null space of a
redundant mode (:func:`~wag_gym.mechanics.instant.null_direction`), ``v_start``/``v_end`` let the
object switch on the move (:func:`~wag_gym.trajectory.segment_state_bc`), ``a_start`` (with
``q_start``/``v_start``) starts the object from a measured state (the closed loop,
:func:`~wag_gym.trajectory.segment_state_measured`), and :func:`can_switch` refuses S->R while
the contact still slips.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import simpson

from wag_gym.failures import FailureCode, describe_failure
from wag_gym.mechanics.assembly import assemble
from wag_gym.mechanics.contact import N_FIELDS, contact_kinematics
from wag_gym.mechanics.instant import N_SETTINGS, NULL_SPEED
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
from wag_gym.mechanics.linalg import gram, rmatvec, solve_small
from wag_gym.mechanics.reference import segment_reference
from wag_gym.modes import NONE, ROLL, SLIDE, ContactMode
from wag_gym.task import MAX_STEPS, TaskParams
from wag_gym.trajectory import nominal_pose, segment_state_measured

__all__ = [
    "SolverSettings",
    "Failure",
    "ContactEvent",
    "PlanResult",
    "solve_segment",
    "segment_cost",
    "concatenate_results",
    "check_state",
    "inelastic_touch",
    "continue_segment",
    "SegmentPolynomial",
    "can_switch",
    "NULL_SPEED",
]


@dataclass(frozen=True)
class SolverSettings:
    """Numerical settings of the inverse problem.

    Attributes:
        baumgarte: Rate ``lam`` [1/s] of the constraint stabilisation ``v_dot = -2 lam v -
            lam^2 gap`` on the contact rows.
        null_damping: Damping rate [1/s] of the null-space joint motion of a redundant mode
            toward zero, or toward the ``null_motion`` target of :func:`solve_segment`.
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
        ends_segment: The touch ended the segment (``on_event="stop"``); then ``joined_as`` and
            ``mode_after`` are None (the caller chooses the mode), the velocity jump is not
            applied (0), and ``admissible`` says whether the touch lies on the link.
        contacts_after: The links in contact after the touch.
    """

    time: float
    segment: int
    link: int
    joined_as: str | None
    mode_after: str | None
    penetration: float
    normal_velocity: float
    tangential_velocity: float
    joint_velocity_jump: float
    admissible: bool
    ends_segment: bool = False
    contacts_after: tuple[int, ...] = ()

    def as_dict(self) -> dict:
        """The fields as a dict; the stop rule's two fields only for a stopping touch (so that
        the join rule's summaries stay as they were)."""
        d = dataclasses.asdict(self)
        if not self.ends_segment:
            del d["ends_segment"], d["contacts_after"]
        else:
            d["contacts_after"] = list(self.contacts_after)
        return d


@dataclass(frozen=True, eq=False)
class SegmentPolynomial:
    """The object's trajectory on a segment: from ``q_a`` (velocity ``v_a``, acceleration
    ``a_a``) at ``t_a`` to ``q_b`` (``v_b``, zero acceleration) at ``t_b`` (eq. 29-30 when the
    velocities and ``a_a`` vanish; the quintic Hermite of
    :func:`~wag_gym.trajectory.segment_state_measured` otherwise)."""

    t_a: float
    t_b: float
    q_a: np.ndarray
    q_b: np.ndarray
    v_a: np.ndarray
    v_b: np.ndarray
    a_a: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def state(self, t: float):
        """``(q, q_dot, q_ddot)`` at ``t``."""
        return segment_state_measured(
            self.q_a, self.q_b, self.v_a, self.v_b, self.a_a, self.t_a, self.t_b, t
        )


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
        start_jumps: Per segment, the norm of the joint-velocity change applied at its first
            instant by an inelastic touch (``solve_segment(..., touch=True)``), else 0 [rad/s].
        null_motions: Per segment, its ``null_motion`` decision.
        polynomials: Per segment, the object's :class:`SegmentPolynomial` (what a continuation
            after a stopping touch re-uses, :func:`continue_segment`).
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
    start_jumps: list[float] = field(default_factory=list)
    null_motions: list[float] = field(default_factory=list)
    polynomials: list[SegmentPolynomial] = field(default_factory=list)

    @property
    def final_theta(self) -> np.ndarray:
        return self.theta[-1].copy()

    @property
    def stop_events(self) -> list[ContactEvent]:
        """The touches that ended the last computed segment (``on_event="stop"``), else []."""
        if not self.events or len(self.segment) == 0:
            return []
        last, t_end = int(self.segment[-1]), float(self.t[-1])
        return [
            e
            for e in self.events
            if e.ends_segment and e.segment == last and abs(e.time - t_end) <= 1e-9
        ]

    @property
    def stopped(self) -> bool:
        """Whether the last segment ended early at a touch (``on_event="stop"``)."""
        return bool(self.stop_events)

    @property
    def contacts_after(self) -> tuple[int, ...]:
        """The links in contact at the end: the final mode's plus those of a stopping touch.

        After a ``on_event="stop"`` result, the next segment's mode must name exactly these
        links (any R/S combination of them, :func:`wag_gym.modes.modes_for_contacts`).
        """
        links = set(ContactMode(self.modes[-1]).contacts) if self.modes else set()
        links.update(e.link for e in self.stop_events)
        return tuple(sorted(links))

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


def inelastic_touch(
    task: TaskParams,
    mode: ContactMode | str,
    q: np.ndarray,
    q_dot: np.ndarray,
    theta: np.ndarray,
    theta_dot: np.ndarray,
) -> tuple[np.ndarray, float]:
    """The inelastic touch: the smallest joint-velocity change that satisfies the mode's rows.

    ``theta_dot + J_A^T (J_A J_A^T)^-1 v_A`` with ``v_A = G_A^T q_dot - J_A theta_dot`` the
    relative velocity of the rows of eq. 18 (normal rows of every contact, tangential rows of the
    rolling ones), so that afterwards ``v_A = 0``: the finger stops penetrating and, for a new
    rolling contact, sticks; the object's motion is prescribed. The same rule as the kernel's
    "join" event.

    Returns:
        ``(theta_dot_after, norm of the change)``.
    """
    mode = ContactMode.parse(mode)
    p = task.packed()
    codes = mode.codes
    C = np.zeros((4, N_FIELDS))
    q = np.asarray(q, dtype=float)
    q_dot = np.asarray(q_dot, dtype=float)
    theta = np.asarray(theta, dtype=float)
    theta_dot = np.asarray(theta_dot, dtype=float)
    for k in range(4):
        if codes[k] != NONE:
            contact_kinematics(p, q, q_dot, theta, theta_dot, k, C[k])
    _, JA, _, _, _, vel, _ = assemble(codes, C, np.ones(4), task.mu)
    if JA.shape[0] == 0:
        return theta_dot.copy(), 0.0
    y, _ = solve_small(gram(JA), vel)
    dth = rmatvec(JA, y)
    return theta_dot + dth, float(np.sqrt(np.sum(dth * dth)))


def switch_refusal(
    mode_from: ContactMode | str,
    mode_to: ContactMode | str,
    slip_velocities,
    tol: float = 1e-6,
    release: bool = False,
) -> str | None:
    """Why a switch from ``mode_from`` to ``mode_to`` is refused now, or None if allowed.

    On the move (``solve_segment(..., v_start=...)``) a switch happens while the object and the
    hand keep moving. R->S is always possible: a rolling contact has zero relative tangential
    velocity at every instant, so it simply starts to slide. S->R is not while the contact
    still slips: rolling imposes ``v_T = 0`` (eq. 18), which a finite slip velocity violates,
    and stopping it would take an impulsive tangential force. So S->R is refused while
    ``|v_T| > tol``; at rest (eq. 30) ``v_T = 0`` and any mode may follow. A link in contact
    in ``mode_from`` that is free in ``mode_to`` is a release, refused ("contacts never break")
    unless ``release`` (the link lifts off; docs/modeling.md §4); links new in ``mode_to`` are
    touches, allowed (see :func:`inelastic_touch`).

    Args:
        mode_from: The mode ending at the switch.
        mode_to: The requested next mode.
        slip_velocities: Relative tangential velocity per link at the switch [m/s], shape (4,)
            (``PlanResult.slip_velocity[-1]``).
        tol: Slip speed [m/s] below which a contact counts as stuck.
        release: Whether a link may leave the object.

    Returns:
        A description of the refusal, or None.
    """
    a = ContactMode.parse(mode_from)
    b = ContactMode.parse(mode_to)
    v = check_state("slip_velocities", slip_velocities, 4)
    ca, cb = a.codes, b.codes
    for k in range(4):
        if ca[k] != NONE and cb[k] == NONE and not release:
            return f"link {k} would leave the object: contacts never break"
        if ca[k] == SLIDE and cb[k] == ROLL and abs(v[k]) > tol:
            return (
                f"S->R on link {k} while it slips at {v[k]:.3g} m/s (> {tol:g}): the slip must "
                "stop first"
            )
    return None


def can_switch(
    mode_from: ContactMode | str,
    mode_to: ContactMode | str,
    slip_velocities,
    tol: float = 1e-6,
    release: bool = False,
) -> bool:
    """Whether the switch is allowed now; see :func:`switch_refusal` for the rule."""
    return switch_refusal(mode_from, mode_to, slip_velocities, tol, release) is None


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
    *,
    t_a: float | None = None,
    t_b: float | None = None,
    v_start: np.ndarray | None = None,
    v_end: np.ndarray | None = None,
    a_start: np.ndarray | None = None,
    null_motion: float = 0.0,
    on_event: str = "join",
    touch: bool = False,
) -> PlanResult:
    """Solve the inverse problem on ``[t_start, t_end]`` for one mode.

    The object follows the segment polynomial on ``[t_a, t_b]`` (default ``[t_start, t_end]``)
    from ``q_start`` to ``q_end``: the rest-to-rest quintic of eq. 29-30, or with ``v_start``/
    ``v_end`` the quintic Hermite with those end velocities (switching on the move,
    :func:`~wag_gym.trajectory.segment_state_bc`), and with ``a_start`` also that acceleration at
    ``t_a`` (a measured start, the closed loop: :func:`~wag_gym.trajectory.segment_state_measured`,
    docs/modeling.md §6). The hand is solved over ``[t_start, t_end]``,
    a part of ``[t_a, t_b]``: with ``t_start > t_a`` a segment that a touch stopped
    (``on_event="stop"``) continues the same object trajectory from a moving state.

    Args:
        task: Task parameters.
        mode: The contact mode at ``t_start`` (under ``on_event="join"`` contact events may
            extend it).
        t_start: Start of the solved interval ``t_j`` [s].
        t_end: Its end ``t_j+1`` [s], > ``t_start``.
        theta: Joint angles at ``t_start``.
        theta_dot: Joint velocities at ``t_start`` (default zero: at rest, eq. 30).
        settings: Solver settings.
        q_start, q_end: Poses at ``t_a`` and ``t_b``; default the nominal trajectory there
            (eq. 29).
        segment_index: Recorded in the result.
        engine: ``"compiled"`` (the numba kernel, closed-form forces) or ``"reference"``
            (numpy + qpsolvers, :mod:`wag_gym.mechanics.reference`; under ``"join"`` it stops
            at a contact event).
        solver: qpsolvers solver of the reference engine.
        t_a, t_b: The interval of the segment polynomial, ``t_a <= t_start < t_end <= t_b``
            (default ``t_start`` and ``t_end``).
        v_start, v_end: Object velocities at ``t_a`` and ``t_b``, shape (3,) (default zero:
            rest to rest, eq. 30, by the same arithmetic as today).
        a_start: Object acceleration at ``t_a``, shape (3,) (default zero, bit for bit today's
            segments): with ``q_start`` and ``v_start`` a measured state, which the segment
            rejoins ``q_end`` from; the contact rows' gap and slip at such a state are closed by
            the Baumgarte stabilisation (``settings.baumgarte``; docs/modeling.md §5).
        null_motion: The redundancy decision, dimensionless in ``[-1, 1]``: the null-space
            joint velocity of a mode with a one-dimensional null space of ``J_A`` (RS, 3S) is
            damped (rate ``settings.null_damping``) toward ``null_motion * NULL_SPEED * n`` with
            ``n`` the unit null vector signed so that positive moves the sliding contact toward
            its link's tip (:func:`~wag_gym.mechanics.instant.null_direction`). 0 is today's
            damped minimum-norm solution, bit for bit; a no-op for modes without (or with a
            more than one-dimensional) null space.
        on_event: ``"join"`` (default): a touching link joins the mode (docs/modeling.md §4);
            ``"stop"``: the touch ends the segment (see the module docstring), except a touch
            on the segment's last instant, which joins (nothing is left to continue).
        touch: Apply the inelastic touch (:func:`inelastic_touch`) for ``mode``'s rows at
            ``t_start`` before solving, as after a ``"stop"`` touch; its size is recorded in
            ``start_jumps``.

    Returns:
        The segment's :class:`PlanResult`.
    """
    mode = ContactMode.parse(mode)
    settings = settings or SolverSettings()
    t_start = float(t_start)
    t_end = float(t_end)
    if not (math.isfinite(t_start) and math.isfinite(t_end)) or t_end <= t_start:
        raise ValueError(f"segment times must be finite with t1 > t0, got t0={t_start}, t1={t_end}")
    ta = t_start if t_a is None else float(t_a)
    tb = t_end if t_b is None else float(t_b)
    if not (math.isfinite(ta) and math.isfinite(tb)) or not ta <= t_start < t_end <= tb:
        raise ValueError(
            f"the solved interval [{t_start}, {t_end}] must lie in the segment polynomial's "
            f"[t_a, t_b] = [{ta}, {tb}]"
        )
    if on_event not in ("join", "stop"):
        raise ValueError(f"on_event must be 'join' or 'stop', got {on_event!r}")
    null_motion = float(null_motion)
    if not (math.isfinite(null_motion) and -1.0 <= null_motion <= 1.0):
        raise ValueError(f"null_motion must be in [-1, 1], got {null_motion}")
    theta = check_state("theta", theta, 4)
    theta_dot = np.zeros(4) if theta_dot is None else check_state("theta_dot", theta_dot, 4)
    qa = check_state(
        "q_start",
        nominal_pose(task.q_start, task.q_goal, task.t_goal, ta) if q_start is None else q_start,
        3,
    )
    qb = check_state(
        "q_end",
        nominal_pose(task.q_start, task.q_goal, task.t_goal, tb) if q_end is None else q_end,
        3,
    )
    va = np.zeros(3) if v_start is None else check_state("v_start", v_start, 3)
    vb = np.zeros(3) if v_end is None else check_state("v_end", v_end, 3)
    aa = np.zeros(3) if a_start is None else check_state("a_start", a_start, 3)
    jump = 0.0
    if touch:
        q0, qd0, _ = segment_state_measured(qa, qb, va, vb, aa, ta, tb, t_start)
        theta_dot, jump = inelastic_touch(task, mode, q0, qd0, theta, theta_dot)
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
        ta,
        tb,
        theta,
        theta_dot,
        n_steps,
        settings.vector(),
        t_start,
        t_end,
        va,
        vb,
        aa,
        null_motion * NULL_SPEED,
        on_event == "stop",
    )
    if engine not in ("compiled", "reference"):
        raise ValueError(f"engine must be 'compiled' or 'reference', got {engine!r}")

    def run(stop: bool) -> PlanResult:
        call_args = (*args[:-1], stop)
        if engine == "compiled":
            return _segment_result(segment_kernel(*call_args), mode, segment_index)
        return _segment_result(segment_reference(*call_args, solver=solver), mode, segment_index)

    result = run(on_event == "stop")
    if result.stopped and result.t[-1] >= t_end - 1e-9:
        # a touch on the segment's last instant leaves nothing to continue: the link joins
        # (the join rule), and the caller's next decision chooses the new contact set's mode
        result = run(False)
    result.start_jumps = [jump]
    result.null_motions = [null_motion]
    result.polynomials = [SegmentPolynomial(ta, tb, qa, qb, va, vb, aa)]
    return result


def continue_segment(
    task: TaskParams,
    stopped: PlanResult,
    mode: ContactMode | str,
    t_end: float | None = None,
    settings: SolverSettings | None = None,
    null_motion: float = 0.0,
    on_event: str = "stop",
    engine: str = "compiled",
    solver: str = "daqp",
) -> PlanResult:
    """Continue the last segment of ``stopped`` after its touch, in a mode the caller chose.

    ``solve_segment`` from the touch state (joint angles and velocities of the last instant,
    the object moving along the same :class:`SegmentPolynomial`) to ``t_end`` (default the
    polynomial's ``t_b``) with the inelastic touch of :func:`inelastic_touch` applied first.
    ``mode`` must name exactly ``stopped.contacts_after``. The segment index is the stopped
    segment's plus one.

    Raises:
        ValueError: when ``stopped`` did not stop at a touch, or ``mode`` names other contacts.
    """
    if not stopped.stopped or not stopped.polynomials:
        raise ValueError("continue_segment needs a result that a touch stopped (on_event='stop')")
    mode = ContactMode.parse(mode)
    if mode.contacts != stopped.contacts_after:
        raise ValueError(
            f"mode {mode} must name the contacts after the touch, links "
            f"{list(stopped.contacts_after)}"
        )
    poly = stopped.polynomials[-1]
    return solve_segment(
        task,
        mode,
        float(stopped.t[-1]),
        poly.t_b if t_end is None else t_end,
        stopped.theta[-1],
        stopped.theta_dot[-1],
        settings,
        q_start=poly.q_a,
        q_end=poly.q_b,
        segment_index=int(stopped.segment[-1]) + 1,
        engine=engine,
        solver=solver,
        t_a=poly.t_a,
        t_b=poly.t_b,
        v_start=poly.v_a,
        v_end=poly.v_b,
        a_start=poly.a_a,
        null_motion=null_motion,
        on_event=on_event,
        touch=True,
    )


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
    stop_links = [int(e[EV_LINK]) for e in events[:n_events] if int(e[EV_CHAR]) == NONE]
    for e in events[:n_events]:
        link = int(e[EV_LINK])
        stops = int(e[EV_CHAR]) == NONE  # on_event="stop": the mode is not chosen
        if stops:
            char = mode_after = None
            contacts_after = tuple(sorted(set(mode.contacts) | set(stop_links)))
        else:
            char = "R" if int(e[EV_CHAR]) == ROLL else "S"
            after = ContactMode.from_codes(_mode_after(mode, events[: len(evs) + 1]))
            mode_after, contacts_after = str(after), after.contacts
        evs.append(
            ContactEvent(
                time=float(e[EV_TIME]),
                segment=segment_index,
                link=link,
                joined_as=char,
                mode_after=mode_after,
                penetration=float(e[EV_PENETRATION]),
                normal_velocity=float(e[EV_VN]),
                tangential_velocity=float(e[EV_VT]),
                joint_velocity_jump=float(e[EV_DTHETA]),
                admissible=int(e[EV_CODE]) == 0,
                ends_segment=stops,
                contacts_after=contacts_after,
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
            if e.ends_segment:
                condition = f"contact event: link {e.link} touched the object: {failure.condition}"
            else:
                condition = (
                    f"contact event: link {e.link} touched the object and the new mode "
                    f"{e.mode_after} violates {failure.condition}"
                )
            failure = dataclasses.replace(failure, condition=condition)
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
        start_jumps=[j for r in parts for j in r.start_jumps],
        null_motions=[m for r in parts for m in r.null_motions],
        polynomials=[c for r in parts for c in r.polynomials],
    )
