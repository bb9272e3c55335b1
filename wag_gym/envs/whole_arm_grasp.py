"""WholeArmGrasp-v0: the paper's hybrid plan as a Gymnasium environment."""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import functools
import math
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from wag_gym.envs.mismatch import MismatchRanges, PlantDraw, check_mismatch, draw_plant
from wag_gym.envs.physics import MeasuredState, SegmentOutcome, make_physics
from wag_gym.envs.rendering import HumanWindow, check_render_size, render_frame
from wag_gym.failures import FailureCode
from wag_gym.grasp import Grasp, GraspCandidate, initial_grasp
from wag_gym.mechanics.contact import CF_GAP, CF_VN, CF_VT, contact_records
from wag_gym.mechanics.feasibility import (
    check_feasibility,
    check_feasibility_batch,
    mode_matrices,
)
from wag_gym.mechanics.instant import counting_condition
from wag_gym.mechanics.inverse import (
    PlanResult,
    SegmentPolynomial,
    SolverSettings,
    inelastic_touch,
    solve_segment,
    switch_refusal,
)
from wag_gym.modes import (
    N_MODES,
    N_RELEASE_MODES,
    ContactMode,
    action_index,
    decode_mode,
    is_canonical,
    released_link,
)
from wag_gym.task import DEFAULT_TASK, TaskParams
from wag_gym.trajectory import nominal_pose, switch_velocities

__all__ = ["WholeArmGraspEnv", "Segment", "candidate_modes"]

OBS_SIZE = 37
_TASK_FAMILIES = ("default", "random", "dexterous")
_EVENT_RULES = ("join", "decide")
_FEEDBACK = ("open", "closed", "fallback")

#: The attributes that make up an episode's state (:meth:`WholeArmGraspEnv.snapshot`).
_EPISODE_STATE = (
    "t", "decisions", "theta", "theta_dot", "mode", "q_measured", "theta_measured",
    "theta_dot_measured", "contact_positions", "episode_cost", "segments", "_touch", "_poly",
    "_contacts_after", "_end_slip", "_status", "_measured", "_planned_joints",
)  # fmt: skip
#: Why ``step`` refuses, by the env's status (``"running"``: it steps).
_NOT_RUNNING = {
    "new": "step() called before reset(); call reset() first",
    "terminated": "step() called after the episode terminated; call reset() first",
    "closed": "step() called after close(); call reset() first",
    "unpickled": "this PyBullet env was unpickled mid-episode and its PyBullet world is not "
    "pickled; call reset() first",
}


@functools.cache
def candidate_modes(
    contacts: tuple[int, ...], n_modes: int = N_MODES
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The canonical mode indices of the contacts present (among the first ``n_modes``:
    releases with ``N_RELEASE_MODES``), those that pass the counting conditions (22)-(23), and
    their codes: the candidates :meth:`WholeArmGraspEnv.action_masks` checks.

    Returns:
        ``(canonical, counted, codes)``: index arrays and the mode codes of ``counted``, shape
        (len(counted), 4). Shared between calls: not to be modified.
    """
    canonical = [i for i in range(n_modes) if is_canonical(i, contacts)]
    counted = [i for i in canonical if counting_condition(decode_mode(i, contacts).codes) == 0]
    codes = np.array([decode_mode(i, contacts).codes for i in counted], dtype=np.int64)
    return np.array(canonical), np.array(counted, dtype=np.int64), codes.reshape(-1, 4)


def _check_real(name: str, value, minimum: float = 0.0) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    if isinstance(value, bool) or not math.isfinite(v) or v < minimum:
        raise ValueError(f"{name} must be a finite number >= {minimum:g}, got {value!r}")
    return v


def _check_tolerance(value) -> tuple[float, float]:
    try:
        pos, ang = (float(v) for v in value)
        ok = all(math.isfinite(v) and v > 0 for v in (pos, ang))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(
            "goal_tolerance must be two finite tolerances > 0, (position [m], angle [rad]), "
            f"got {value!r}"
        )
    return pos, ang


@dataclass
class Segment:
    """One executed segment of an episode.

    Attributes:
        plan: The model's plan of the segment (:func:`~wag_gym.mechanics.inverse.solve_segment`).
        execution: PyBullet's :class:`~wag_gym.sim.executor.ExecutionResult` (None with the
            model physics).
    """

    plan: PlanResult
    execution: object | None


class WholeArmGraspEnv(gym.Env):
    """Whole-arm grasp with switching contact modes (the paper's section 5 task).

    ## Description
    A planar hand with a fixed palm and two fingers of two links each moves an elliptical object
    from its initial to its goal pose in ``t_goal`` seconds, in the vertical plane, with rolling
    and sliding contacts on any link (a *whole-arm* grasp). The object follows the paper's
    nominal straight-line trajectory in rest-to-rest segments (eq. 29-30); each decision chooses
    the **contact mode** of the next segment and its **switching time**, as in the paper's hybrid
    plan (section 4). The environment solves the inverse problem of the segment (section 4.3:
    joint motion, contact forces, joint torques) and, by default, **executes it in PyBullet**
    with the planned torques as feedforward plus PD tracking of the planned joint trajectory
    (:mod:`wag_gym.sim.executor`). Links that touch the object during a segment join the mode
    ("contacts never break"); with ``event_rule="decide"`` the touch is a decision instead (see
    *Contact events as decisions* below). ``step`` reads decode -> check -> plan -> run ->
    bookkeeping; the run is the physics backend's (:mod:`wag_gym.envs.physics`).

    **Contact events as decisions** (``event_rule="decide"``). A segment ends at the
    instant a free link touches the object (``solve_segment(..., on_event="stop")``): the env's
    time becomes the touch time (not the requested switching time) and the object is moving
    along the segment's polynomial. ``info["touch"]`` and ``info["contact_events"]`` report it.
    The next decision chooses *any* mode of the new contact set (the masks list those that pass
    (22)-(28), and eq. 32 with ``mask_forces``, at the moving state after their inelastic
    touch) and **continues the same object polynomial to its end**, the switching time chosen
    before the touch: the switching fraction of that decision chooses nothing (it is ignored).
    The continuation is a decision (it counts toward ``max_decisions``). A segment keeps today's
    join rule when no decision would be left for its continuation (and, if that ended before
    ``t_goal``, for one more), so episodes still end at ``t_goal`` within ``max_decisions``.

    **Switching on the move** (``switch_on_move=True``): the object keeps the nominal
    line's velocity at every interior switch (the quintic Hermite of
    :func:`~wag_gym.trajectory.switch_velocities`; at rest at 0 and ``t_goal``), instead of
    stopping there (eq. 30). R->S is allowed in motion; S->R of a link that still slips is
    refused (:func:`~wag_gym.mechanics.inverse.can_switch`): masked out, and if chosen the
    episode fails with ``FailureCode.SWITCH_REFUSED`` and the link and slip speed named. At a
    touch (which is also a moving state) the same rule applies to the links already in contact.

    **Closed loop** (``feedback="closed"``, PyBullet physics). By default (``"open"``) the
    next decision starts from the *model's* planned end state whatever PyBullet measured: the
    plan is executed open loop. With ``"closed"`` every decision after the first starts from
    the world's state as PyBullet measured it at the segment's end: the object's pose, velocity
    and acceleration (:class:`~wag_gym.envs.physics.MeasuredState`) and the joint angles and
    velocities. The next segment's object trajectory starts there and rejoins the segment's
    end pose (the nominal pose at the switching time, at rest; after a stopping touch the
    stopped polynomial's end) with the quintic of
    :func:`~wag_gym.trajectory.segment_state_measured` (docs/modeling.md §6). The masks and the
    check at ``t_j`` judge the mode at that measured state. The model's contact rows there have
    a gap and, for rolling contacts, a slip that the Baumgarte stabilisation of the inverse
    problem closes within about ``7 / baumgarte`` (0.14 s); the segment's gap tolerance grows by
    the gap the stabilisation may still show, ``|gap| + |v_N| / (e lam)`` at the start
    (docs/modeling.md §5). ``info["start_gap"]`` [m] and ``info["start_slip"]`` [m/s] give the
    largest gap of the links in contact and the largest slip of the rolling ones at the state
    the next decision starts from (open loop: the model's own, about 1e-9 m, and after a
    stopping touch the new link's penetration of at most one step's approach), and
    ``info["contacts_measured"]`` the links PyBullet found touching at the segment's end. With
    ``physics="model"`` the world is the model and ``"closed"`` equals ``"open"`` bit for bit.

    From a measured state the model refuses many segments that it admits from its own planned
    state: at a touch PyBullet's impact leaves a velocity jump and an acceleration spike, and a
    mode whose forces are fixed by the object's motion (``2 n_R + n_S = 3``, e.g. SS-S) then
    needs a tensile normal force (eq. 6). ``feedback="fallback"`` starts each decision from the
    measured state as ``"closed"`` does, but where the model refuses the segment from there it
    plans that segment from the model's planned state (the joints' planned end state and the
    object's planned pose, as ``"open"`` does) and PyBullet tracks it from where the world is:
    open loop for that segment only. ``info["fallback"]`` marks such a segment; the masks and
    :meth:`mode_refusal` admit a mode that either state admits. ``"fallback"`` equals
    ``"closed"`` whenever the measured state is admitted, and ``"open"`` with
    ``physics="model"``.

    **Model-plant mismatch** (``mismatch=True``, the ``*Mismatch*`` ids): every reset draws a
    plant from ``np_random`` (``reset(seed=...)`` fixes it) that PyBullet simulates and the model
    never sees: object mass and inertia +-15 %, friction +-25 %, link radius +-2 mm, joint
    damping 0-0.05 N m s/rad and torque noise of 2 % + 0.05 N m
    (:class:`~wag_gym.envs.mismatch.MismatchRanges`, whose docstring says why).
    ``info["plant"]`` records the draw (an empty dict without mismatch). The observation is
    the measured one, as always; the draw does nothing with ``physics="model"``. A
    :class:`~wag_gym.envs.mismatch.PlantDraw` as ``mismatch`` is a fixed plant, the same at
    every reset (for sensitivity studies: one quantity at a time).

    ## Action Space
    ``Tuple((Discrete(16), Box(0, 1, (1,), float32)))``:

    * the mode index ``m``: bit ``k`` set means link ``k`` (0 f1l1, 1 f1l2, 2 f2l1, 3 f2l2)
      slides, clear means it rolls; it applies to the links in contact, others are ``-``;
    * the switching fraction ``u``: the next switching time is
      ``t_next = t + min_segment + u (t_goal - t - min_segment)``; when fewer than
      ``min_segment`` seconds would remain after it, or at the ``max_decisions``-th decision,
      the segment runs to ``t_goal`` (final-segment rule). Right after a stopping touch
      (``event_rule="decide"``) ``u`` is ignored: the continuation ends at the stopped
      segment's switching time.

    With ``redundancy=True`` the parameters are ``Box([0, -1], [1, 1], (2,), float32)``:
    ``(u, null_motion)``. ``null_motion`` (dimensionless, in [-1, 1]) steers the
    one-dimensional null space of ``J_A`` of a redundant mode (RS, 3S): the null-space joint
    velocity is damped toward ``null_motion * NULL_SPEED * n`` (``NULL_SPEED = 1 rad/s``, ``n``
    the unit null vector signed so that positive slides the sliding contact toward its link's
    tip, negative toward the joint; docs/modeling.md section 5). 0 is today's minimum-norm
    solution bit for bit, and the parameter is a no-op for modes with four rows (RR, 2SR, 4S).
    A fraction alone (shape (1,)) means ``null_motion = 0``.

    With ``release=True`` the mode index is ``Discrete(80)``: ``16 (k + 1) + b`` releases link
    ``k`` of the contacts present (it leaves the object; ``b`` applies to the others) and
    ``0..15`` are as above (:func:`wag_gym.modes.decode_mode`, :func:`~wag_gym.modes.action_index`).
    A release is checked like any mode, on the remaining contacts; a released link that does not
    leave the object fails with ``FailureCode.RELEASE_REFUSED``; one that comes back touches
    down as a contact event (the re-grasp; docs/modeling.md §4).

    :meth:`action_masks` gives the mode indices that satisfy (22)-(28) at the current state with
    the contacts present (canonical indices only) and, with ``mask_forces=True`` (default), whose
    contact-force problem (eq. 32) is feasible there. This goes beyond the paper's conditions on
    purpose: on the default task (22)-(28) hold for every mode that passes the counting at every
    switching state, while the force problem at rest rules out, e.g., ``-R-S`` before about
    1 s; ``mask_forces=False`` gives the paper's conditions alone. The same check decides
    whether the chosen mode is feasible at ``t_j``. The SB3-ready encodings are
    ``gymnasium.ActionWrapper`` wrappers that apply to any variant: :mod:`wag_gym.envs.encodings`.

    The switching fraction may be given at any float precision (a float32 array as sampled from
    the space, a float64 array or a plain number); it is used as given.

    ## Observation Space
    ``Box(float32, shape (37,))`` with finite bounds; values are clipped to them (right after a
    stopping touch, the new link is in contact (16-19, 20-23) with no mode yet (24-35: none)):

    ======  ===================================================================  =============
    index   field                                                                bounds
    ======  ===================================================================  =============
    0       time ``t / t_goal``                                                  [0, 1]
    1       time left ``(t_goal - t) / t_goal``                                  [0, 1]
    2-4     object pose ``x, z`` [m], ``phi`` [rad] (PyBullet's, or the model's)  +-1, +-pi
    5-7     pose error to the goal ``q_goal - q``                                 +-1, +-pi
    8-11    joint angles ``theta`` wrapped to [-pi, pi]                           +-pi
    12-15   joint velocities [rad/s]                                              +-20
    16-19   link ``k`` in contact (0 or 1)                                         [0, 1]
    20-23   contact position along link ``k`` / link length (0 if free)            [0, 1]
    24-35   current mode, one-hot per link over (none, rolling, sliding)          [0, 1]
    36      decisions taken / ``max_decisions``                                   [0, 1]
    ======  ===================================================================  =============

    ## Rewards
    ``reward = -reward_scale * cost`` with ``cost = int tau^T tau dt`` of the torques actually
    applied during the segment (eq. 31; in PyBullet, the feedforward plus PD torques; with
    ``physics="model"``, the planned ones). A failure adds ``failure_penalty`` to the cost, by
    default ``4 torque_limit^2 t_goal``: the largest cost any successful episode can have (every
    joint at the torque limit throughout), so failing never pays. ``info`` carries the raw cost,
    the planned cost and the penalty.

    ## Starting State
    The object at rest at ``q_start``, the hand at rest in the task's initial grasp
    (:func:`wag_gym.grasp.initial_grasp`: second links touching), mode ``-R-R``. The default id is
    the paper's task exactly (deterministic). With ``task_family="random"`` (or the id
    ``WholeArmGraspRandom-v0``) each reset draws a task of :mod:`wag_gym.envs.task_family` from
    ``np_random``; with ``task_family="dexterous"`` (the ``WholeArmGraspDexterous*`` ids) a task
    of the dexterous tier's ``train`` split, from the grasp the tier names.
    ``reset(options={"task_family": "random"})`` or ``options={"task_seed": n}`` (task ``n`` of
    the family: of the tier when the family is ``dexterous``, else of the randomized family) or
    ``options={"task": TaskParams(...)}`` select per episode;
    ``options={"task": ..., "grasp": g}`` starts that task from another admissible grasp ``g``
    (a :class:`~wag_gym.grasp.Grasp` or :class:`~wag_gym.grasp.GraspCandidate`, e.g. of
    :func:`wag_gym.grasp.admissible_grasps`).

    ## Episode End
    *Termination*: the segment reached ``t_goal`` (success when the object is within
    ``goal_tolerance`` = (5 mm, 1 deg) of the goal pose: ``info["is_success"]``), or a failure:
    the chosen mode violates (22)-(28) at ``t_j`` or along the segment, a switch on the move is
    refused (``switch_on_move=True``), or the inverse problem
    fails: QP infeasible, contact past a link end, ...), a planned torque exceeds
    ``torque_limit``, PyBullet loses a contact of the mode, or the object drifts from the plan by
    more than the executor's tolerance (10 mm, 5 deg). *Truncation* never happens: the decision
    cap forces the last segment to ``t_goal``, so every episode terminates within
    ``max_decisions`` steps. Every failure has a :class:`~wag_gym.failures.FailureCode` in
    ``info["failure_code"]`` (0 on success), the time of the failure in ``info["failure_time"]``
    [s] (the decision's time for a mode refused at ``t_j``) and the failing link, if any, in
    ``info["failure_link"]`` (-1 for none).

    ``step`` raises ``RuntimeError`` with the reason when the env cannot step: before the first
    ``reset``, after termination, after ``close`` and in an unpickled PyBullet copy (its
    PyBullet world is not pickled).

    ## Arguments
    ``gym.make("WholeArmGrasp-v0", physics="pybullet", task=None, task_family="default",
    task_pool=None, min_segment=0.1, max_decisions=10, torque_limit=30.0, reward_scale=0.01,
    failure_penalty=None, goal_tolerance=(0.005, math.radians(1)), mask_forces=True,
    solver_settings=None, execution_settings=None, render_mode=None, render_size=(480, 360),
    event_rule="join", redundancy=False, switch_on_move=False, release=False, feedback="open",
    mismatch=False)``

    * ``physics``: ``"pybullet"`` (default) or ``"model"`` (the inverse problem only, fast).
    * ``task``: a :class:`~wag_gym.task.TaskParams` (default the paper's).
    * ``task_family``: ``"default"``, ``"random"`` or ``"dexterous"``; ``task_pool``: draw random
      tasks from the family's first ``task_pool`` seeded tasks (cached grasps: fast resets)
      instead of fresh draws (dexterous: the first ``task_pool`` tasks of the train split).
    * ``reward_scale`` and ``failure_penalty``: finite and >= 0; ``goal_tolerance``: two
      positive tolerances (position [m], angle [rad]).
    * ``render_size``: ``(width, height)``, integers in [1, 4096] px.
    * ``execution_settings``: PyBullet's executor (:class:`~wag_gym.sim.executor.ExecutionSettings`,
      or a mapping of its fields such as ``{"object_gain": 4.0}``: object-pose feedback within
      each segment, the joints' references following the measured object, and
      ``"object_integral_gain"`` its integral action, ``"object_integral_last_only"`` that
      action in the last segment alone, ``"contact_gain"`` the contact feedback that closes a
      mode link's measured separation from the object, ``"force_gain"`` its squeeze relief and
      ``"relief_position_limit"`` / ``"relief_angle_limit"`` the relief's release,
      ``"feedback_damping"`` damped least squares in the feedback's joint motions; default None,
      the PD tracking of the planned joints alone).
    * ``render_mode``: ``None``, ``"rgb_array"`` (headless TinyRenderer, uint8 HxWx3) or
      ``"human"`` (the same frame shown with matplotlib). Rolling links are drawn blue, sliding
      links orange, free links grey (the paper's fig. 11 draws them thick and thin). One frame
      per decision; decisions are at least ``min_segment`` = 0.1 s of simulated time apart, so
      ``metadata["render_fps"] = 10`` never plays faster than the physics (a touch with
      ``event_rule="decide"`` may come sooner).
    * ``event_rule``: ``"join"`` (default, the paper's hybrid view: a touching link joins the
      mode, sliding if it arrives slipping, else rolling, the others keep theirs) or
      ``"decide"`` (the touch ends the segment and the next decision chooses the mode; see
      *Contact events as decisions*).
    * ``redundancy``: ``False`` (default) or ``True`` (the ``null_motion`` action parameter, see
      *Action Space*; the encodings follow: Box (18,), Discrete ``null_levels``, Param Box(2)).
    * ``switch_on_move``: ``False`` (default, rest-to-rest segments, eq. 30) or ``True`` (see
      *Switching on the move*).
    * ``release``: ``False`` (default, contacts never break) or ``True`` (a decision may release
      one link; see *Action Space*).
    * ``feedback``: ``"open"`` (default: the next decision starts from the model's planned end
      state), ``"closed"`` (from PyBullet's measured state; see *Closed loop*) or
      ``"fallback"`` (measured where the model admits it, else planned; same section).
    * ``mismatch``: ``False`` (default), ``True`` (the default ranges), a
      :class:`~wag_gym.envs.mismatch.MismatchRanges` or a fixed
      :class:`~wag_gym.envs.mismatch.PlantDraw` (see *Model-plant mismatch*).
    * The defaults of these six reproduce every earlier version's results bit for bit.

    ## Version History
    * v0: initial version; the encodings became ``gymnasium.ActionWrapper`` wrappers (same ids, same
      behaviour; ``env.unwrapped`` is the native env). Issue 14 added ``event_rule``,
      ``redundancy`` and ``switch_on_move`` (defaults: unchanged behaviour), ``info["touch"]``
      and ``info["null_motion"]``, ``FailureCode.SWITCH_REFUSED`` and the experimental
      ``WholeArmGraspDexterous*-v0`` ids; then ``info["failure_time"]``/``["failure_link"]``,
      :meth:`mode_refusal`, :meth:`snapshot`/:meth:`restore`, :meth:`planning_copy` and
      :attr:`continuing` for searches over decisions; then ``release`` (release and re-grasp,
      ``FailureCode.RELEASE_REFUSED``) and :attr:`n_modes`. Issue 10 added ``feedback`` (the
      closed loop on PyBullet's measured state) and ``mismatch`` (defaults: unchanged
      behaviour), ``info["feedback"]``, ``["plant"]``, ``["contacts_measured"]``,
      ``["start_gap"]`` and ``["start_slip"]``, :attr:`plant`, and the
      ``WholeArmGraspMismatch*-v0`` and ``WholeArmGraspDexterousMismatch*-v0`` ids (closed loop
      under mismatch); then a fixed plant (a ``PlantDraw`` as ``mismatch``),
      ``feedback="fallback"`` with ``info["fallback"]``, and :meth:`rehearsal_copy` (a nominal
      PyBullet world for plans rehearsed before they run). Then ``execution_settings`` also
      takes a mapping of the executor's fields, among them ``object_gain`` (object-pose
      feedback within a segment; default 0: unchanged behaviour). Then
      ``object_integral_gain`` (its integral action; default 0: unchanged behaviour). Then
      ``object_integral_last_only`` (that action in the last segment alone; default False). Then
      ``contact_gain`` and ``contact_search`` (the contact feedback; default 0: unchanged
      behaviour). Then ``force_gain``, ``relief_position_limit`` and ``relief_angle_limit``
      (the contact feedback's squeeze relief and its release; default 0 and None: unchanged
      behaviour). Then ``feedback_damping`` (damped least squares in the feedback's joint
      motions; default 0: unchanged behaviour).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(
        self,
        physics: str = "pybullet",
        task: TaskParams | None = None,
        task_family: str = "default",
        task_pool: int | None = None,
        min_segment: float = 0.1,
        max_decisions: int = 10,
        torque_limit: float = 30.0,
        reward_scale: float = 0.01,
        failure_penalty: float | None = None,
        goal_tolerance: tuple[float, float] = (0.005, math.radians(1.0)),
        mask_forces: bool = True,
        solver_settings: SolverSettings | None = None,
        execution_settings=None,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (480, 360),
        event_rule: str = "join",
        redundancy: bool = False,
        switch_on_move: bool = False,
        release: bool = False,
        feedback: str = "open",
        mismatch: bool | MismatchRanges | PlantDraw = False,
    ):
        if not isinstance(event_rule, str) or event_rule not in _EVENT_RULES:
            raise ValueError(f"event_rule must be 'join' or 'decide', got {event_rule!r}")
        if not isinstance(feedback, str) or feedback not in _FEEDBACK:
            raise ValueError(
                f"feedback must be 'open' (the model's planned state), 'closed' (PyBullet's "
                f"measured state) or 'fallback' (measured, else planned), got {feedback!r}"
            )
        self.mismatch = check_mismatch(mismatch)
        for name, flag in (
            ("redundancy", redundancy),
            ("switch_on_move", switch_on_move),
            ("release", release),
        ):
            if not isinstance(flag, (bool, np.bool_)):
                raise ValueError(f"{name} must be True or False, got {flag!r}")
        if task_family not in _TASK_FAMILIES:
            raise ValueError(
                f"task_family must be 'default', 'random' or 'dexterous', got {task_family!r}"
            )
        if task is not None and not isinstance(task, TaskParams):
            raise ValueError(f"task must be a TaskParams, got {type(task).__name__}")
        if task_pool is not None and (
            isinstance(task_pool, bool) or not isinstance(task_pool, int) or task_pool < 1
        ):
            raise ValueError(f"task_pool must be a positive integer or None, got {task_pool!r}")
        if isinstance(max_decisions, bool) or not (
            isinstance(max_decisions, int) and max_decisions >= 1
        ):
            raise ValueError(f"max_decisions must be a positive integer, got {max_decisions!r}")
        base = task or DEFAULT_TASK
        if not 0.0 < _check_real("min_segment", min_segment) < base.t_goal:
            raise ValueError(
                f"min_segment must lie in (0, t_goal={base.t_goal}), got {min_segment!r}"
            )
        if not _check_real("torque_limit", torque_limit) > 0:
            raise ValueError(f"torque_limit must be > 0, got {torque_limit!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None, 'human' or 'rgb_array', got {render_mode!r}"
            )
        self.physics = physics
        self.task_family = task_family
        self.task_pool = task_pool
        self.min_segment = float(min_segment)
        self.max_decisions = max_decisions
        self.torque_limit = float(torque_limit)
        self.reward_scale = _check_real("reward_scale", reward_scale)
        self._penalty_override = (
            None if failure_penalty is None else _check_real("failure_penalty", failure_penalty)
        )
        self.goal_tolerance = _check_tolerance(goal_tolerance)
        self.mask_forces = bool(mask_forces)
        self.event_rule = event_rule
        self.redundancy = bool(redundancy)
        self.switch_on_move = bool(switch_on_move)
        self.release = bool(release)
        self.feedback = feedback
        self.plant: PlantDraw | None = None
        self.solver_settings = solver_settings or SolverSettings()
        self.execution_settings = execution_settings
        self.render_mode = render_mode
        self.render_size = check_render_size(render_size)
        self._physics = make_physics(
            physics, execution_settings, self.solver_settings, self.min_segment
        )
        self._window = HumanWindow(self.metadata["render_fps"])

        if self.redundancy:  # (switching fraction, null_motion)
            params = spaces.Box(
                np.array([0.0, -1.0], np.float32),
                np.array([1.0, 1.0], np.float32),
                dtype=np.float32,
            )
        else:
            params = spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32)
        self.action_space = spaces.Tuple((spaces.Discrete(self.n_modes), params))
        low, high = self._obs_bounds()
        self.observation_space = spaces.Box(low, high, dtype=np.float32)

        self._base_task = base
        self.task, self.grasp = base, initial_grasp(base)
        self._reset_state()
        self._status = "new"

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode (see the class docstring, *Starting State*).

        Bad options raise before anything changes: the episode in progress, if any, is kept.

        Args:
            seed: Seeds ``np_random`` (used by the randomized family only).
            options: ``{"task_family": "default" | "random" | "dexterous"}``,
                ``{"task_seed": int}`` (of the family) or
                ``{"task": TaskParams}``, optionally with ``"grasp"`` (an admissible grasp of that
                task).

        Returns:
            ``(observation, info)``.
        """
        options = self._check_options(options)
        super().reset(seed=seed)
        self.task, self.grasp = self._choose_task(options)
        if isinstance(self.mismatch, PlantDraw):  # a fixed plant
            self.plant = self.mismatch
        elif self.mismatch is not None:  # after the task: the draw never changes which task
            self.plant = draw_plant(self.mismatch, self.np_random)
        self._reset_state()
        self._physics.reset(self.task, self.theta, self.mode, self.plant)
        self._update_contact_positions()
        self._status = "running"
        if self.render_mode == "human":
            self.render()
        return self._observation(), self._info()

    def step(self, action):
        """Plan and execute one segment: decode -> check -> plan -> run -> bookkeeping.

        Raises:
            RuntimeError: when the env cannot step (before reset, after termination or close,
                an unpickled PyBullet copy), with the reason.
            ValueError: when the action is not in the action space.
        """
        if self._status != "running":
            raise RuntimeError(_NOT_RUNNING[self._status])
        index, frac, null_motion = self.decode_params(action)
        mode = decode_mode(index, self.contacts)
        t_next = self._next_time(frac)
        info = self._info(mode=str(mode), switch_time=t_next, null_motion=null_motion)
        before = dict(info) if self._can_fall_back() else None  # _plan_segment writes info
        plan, failure, code = self._plan_segment(mode, t_next, null_motion, info)
        if failure and before is not None:  # the segment from the model's planned state
            retry = before
            measured = self._start_from_plan()
            plan_b, failure_b, code_b = self._plan_segment(mode, t_next, null_motion, retry)
            if failure_b:  # refused from both: the measured start's refusal is the answer
                self._measured, self.theta, self.theta_dot = measured
            else:
                plan, failure, code, info = plan_b, failure_b, code_b, retry
                info["fallback"] = True
        outcome = None
        if not failure:
            outcome = self._physics.run(plan)
            info.update(outcome.info)
            failure, code = outcome.failure, outcome.code
            self._advance(plan, outcome, t_next)
            info["start_gap"], info["start_slip"] = self.start_residuals()
            if self._touch is not None:
                info["touch"] = self._touch_text()
        self.decisions += 1
        cost = outcome.cost if outcome is not None else 0.0
        penalty = self.failure_penalty if failure else 0.0
        success = False
        if not failure and self.t >= self.task.t_goal:
            success = self._at_goal()
            if not success:
                failure, code = FailureCode.GOAL_MISSED.describe(), FailureCode.GOAL_MISSED
                penalty = self.failure_penalty
                info["failure_time"] = self.t
        self.episode_cost += cost + penalty
        terminated = bool(failure) or self.t >= self.task.t_goal
        if terminated:
            self._status = "terminated"
        info.update(
            cost=cost,
            penalty=penalty,
            episode_cost=self.episode_cost,
            feasible=not failure,
            failure=failure,
            failure_code=int(code),
            is_success=success,
            t=self.t,
            decisions=self.decisions,
            mode=str(self.mode),
        )
        reward = -self.reward_scale * (cost + penalty)
        if self.render_mode == "human":
            self.render()
        return self._observation(), float(reward), terminated, False, info

    def action_masks(self) -> np.ndarray:
        """Mode indices that satisfy (22)-(28) at the current state with the contacts present.

        At a moving state (after a stopping touch with ``event_rule="decide"``, or at an
        interior switch with ``switch_on_move=True``) each mode is checked at the object's
        velocity and acceleration there, after its own inelastic touch when a link has just
        touched, and a switch that :func:`~wag_gym.mechanics.inverse.can_switch` refuses (S->R
        of a link that slips) is masked out: the same verdict as :meth:`step`'s check.

        Only canonical indices (bits of links not in contact clear) are marked, so each mode has
        one valid index. When no mode is feasible (the episode will fail whatever is chosen),
        the canonical modes that pass the counting conditions (22)-(23) are marked instead, so
        that maskable agents always have an action. The candidate modes are checked in one
        compiled call (:func:`~wag_gym.mechanics.feasibility.check_feasibility_batch`), with the
        same verdict as :func:`~wag_gym.check_feasibility` mode by mode.

        Returns:
            Boolean array of shape (:attr:`n_modes`,).
        """
        canon, counted, codes = candidate_modes(self.contacts, self.n_modes)
        mask = self._admitted(counted, codes)
        if self._can_fall_back():  # a mode the planned state admits is admitted too
            with self._planned_start():
                mask |= self._admitted(counted, codes)
        if not mask.any():
            mask[counted if len(counted) else canon] = True
        return mask

    def _admitted(self, counted: np.ndarray, codes: np.ndarray) -> np.ndarray:
        """The feasible ``counted`` modes (their ``codes``) at the current start state alone."""
        mask = np.zeros(self.n_modes, dtype=bool)
        if len(counted) and not self._moving:
            verdicts, _, _ = check_feasibility_batch(modes=codes, **self._check_args())
            mask[counted] = verdicts == 0
        elif len(counted):  # a moving state: per mode (its own inelastic touch, switch rule)
            for i in counted:
                mask[i] = self._refusal(decode_mode(int(i), self.contacts))[1] == 0
        return mask

    def render(self):
        """Render the current state (see ``render_mode``); returns the frame for ``rgb_array``.

        Raises:
            RuntimeError: before the first ``reset`` or after ``close``.
        """
        if self.render_mode is None:
            gym.logger.warn("render() called with render_mode=None; pass render_mode to make()")
            return None
        if self._status in ("new", "closed"):
            raise RuntimeError("render() needs a reset() first (before it, or after close())")
        scene = self._physics.scene_at(self.q_measured, self.theta_measured)
        frame = render_frame(scene, self.mode, self.render_size)
        if self.render_mode == "rgb_array":
            return frame
        self._window.show(frame)
        return None

    def close(self) -> None:
        """Release PyBullet and any window; ``reset`` may start the env again."""
        self._physics.close()
        self._window.close()
        self._status = "closed"

    # ------------------------------------------------------------------ pickling
    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        if self.physics == "pybullet" and self._status == "running":
            self._status = "unpickled"

    # ------------------------------------------------------------------ planning interface
    def snapshot(self) -> dict:
        """The episode's state, for a search that tries several decisions from one state.

        With ``physics="model"`` the state is the whole world: :meth:`restore` of a snapshot makes
        the next :meth:`step` give exactly what it would have given when the snapshot was taken.
        A PyBullet world cannot be rewound this way: plan on :meth:`planning_copy`.

        Returns:
            An opaque dict for :meth:`restore` (arrays copied).

        Raises:
            RuntimeError: with PyBullet physics, or before ``reset`` / after ``close``.
        """
        if self.physics != "model":
            raise RuntimeError(
                "snapshot() needs physics='model' (a PyBullet world cannot be rewound); "
                "search on env.planning_copy() instead"
            )
        if self._status not in ("running", "terminated"):
            raise RuntimeError(f"snapshot() needs a reset env (status {self._status!r})")
        state = {k: getattr(self, k) for k in _EPISODE_STATE}
        for k, v in state.items():
            if isinstance(v, np.ndarray):
                state[k] = v.copy()
        state["segments"] = list(self.segments)
        return state

    def restore(self, state: dict) -> None:
        """Return to a state taken by :meth:`snapshot` of this episode (model physics).

        Raises:
            RuntimeError: with PyBullet physics.
            ValueError: for a dict that is not a snapshot.
        """
        if self.physics != "model":
            raise RuntimeError("restore() needs physics='model' (see snapshot())")
        if not isinstance(state, dict) or set(state) != set(_EPISODE_STATE):
            raise ValueError("restore() takes a dict returned by snapshot()")
        for k, v in state.items():
            setattr(self, k, v.copy() if isinstance(v, np.ndarray) else v)
        self.segments = list(state["segments"])

    def planning_copy(self) -> WholeArmGraspEnv:
        """A model-physics copy of this env in its current state (task, grasp, episode so far).

        The copy has the same arguments and the analytic model as its world, so that a policy
        can search decisions on it (:meth:`snapshot` / :meth:`restore`) and replay the chosen
        ones here; no rendering, and the original is untouched.

        Raises:
            RuntimeError: before ``reset`` or after ``close``.
        """
        twin = self._twin("model", "planning_copy")
        # copy.copy marked a PyBullet env's copy "unpickled"; this one has its (model) world
        twin._status = self._status
        twin._physics.reset(self.task, self.grasp.theta, self.mode)
        twin.segments = list(self.segments)
        return twin

    def rehearsal_copy(self) -> WholeArmGraspEnv:
        """A PyBullet copy of this env at its episode's start, with the nominal plant.

        A planner may rehearse a whole plan there before it commits to it: the simulator in
        the loop. The copy has the same arguments, this episode's task and grasp and the start
        state, whatever has happened since. Its plant is the nominal one even when this env
        draws a mismatch, which the planner never sees. Close the copy when done; replay a
        plan on it with :meth:`reset` ``(options={"task": ..., "grasp": ...})``.

        Raises:
            RuntimeError: before ``reset`` or after ``close``.
        """
        twin = self._twin("pybullet", "rehearsal_copy")
        twin.mismatch = None
        twin.plant = None
        twin._reset_state()
        twin._physics.reset(twin.task, twin.theta, twin.mode, None)
        twin._update_contact_positions()
        twin._status = "running"
        return twin

    def _twin(self, physics: str, caller: str) -> WholeArmGraspEnv:
        """A copy of this env (same arguments and episode) with its own world of ``physics``,
        not yet reset, no rendering, and its own ``np_random`` (the copy never advances ours)."""
        if self._status not in ("running", "terminated"):
            raise RuntimeError(f"{caller}() needs a reset env (status {self._status!r})")
        twin = copy.copy(self)
        twin.physics = physics
        twin.render_mode = None
        twin._window = HumanWindow(self.metadata["render_fps"])
        twin._physics = make_physics(
            physics, self.execution_settings, self.solver_settings, self.min_segment
        )
        twin._np_random = copy.deepcopy(self._np_random)
        return twin

    @property
    def continuing(self) -> bool:
        """True right after a stopping touch (``event_rule="decide"``): the next decision
        chooses the new contact set's mode and continues the stopped segment's polynomial (its
        switching fraction is ignored)."""
        return self._touch is not None

    @property
    def join_mode(self) -> ContactMode | None:
        """Right after a stopping touch, the mode today's join rule would have continued with
        (each touching link sliding if it arrived slipping, ``|v_t| >= slip_v_eps``, else
        rolling; the others keep theirs: docs/modeling.md §4); None otherwise. A plan made under
        the join rule replays in a ``"decide"`` env by answering every touch with it."""
        if self._touch is None:
            return None
        mode = self.mode
        for e in self._touch:
            slips = abs(e.tangential_velocity) >= self.solver_settings.slip_v_eps
            mode = mode.with_link(e.link, "S" if slips else "R")
        return mode

    @property
    def n_modes(self) -> int:
        """Number of mode indices of the action: 16, or 80 with ``release=True`` (index
        ``16 (k + 1) + b`` releases link ``k``: :func:`wag_gym.modes.decode_mode`)."""
        return N_RELEASE_MODES if self.release else N_MODES

    @property
    def failure_penalty(self) -> float:
        """Raw cost added on failure (default: the largest cost of any successful episode)."""
        if self._penalty_override is not None:
            return self._penalty_override
        return 4.0 * self.torque_limit**2 * self.task.t_goal

    @property
    def q_nominal(self) -> np.ndarray:
        """The object's pose on the nominal trajectory at the current switching time (eq. 29)."""
        return nominal_pose(self.task.q_start, self.task.q_goal, self.task.t_goal, self.t)

    def decode(self, action) -> tuple[int, float]:
        """``(mode index, switching fraction)`` of a native action; ValueError for an invalid one.

        The mode index is an integer in ``0..15``; the fraction a real number in [0, 1], given
        as an array of shape (1,) (any float dtype) or as a plain number. With
        ``redundancy=True`` the parameters may also be ``(fraction, null_motion)`` (shape (2,),
        ``null_motion`` in [-1, 1]; :meth:`decode_params` returns it).
        """
        index, frac, _ = self.decode_params(action)
        return index, frac

    def decode_params(self, action) -> tuple[int, float, float]:
        """``(mode index, switching fraction, null_motion)`` of a native action.

        ``null_motion`` is 0 unless ``redundancy=True`` and the action gives it (a fraction
        alone means 0, so the policies of the plain env act on it unchanged).

        Raises:
            ValueError: for an action that is not in the action space.
        """
        sizes = (1, 2) if self.redundancy else (1,)
        try:
            index, params = action
            index = np.asarray(index)
            params = np.asarray(params, dtype=float).reshape(-1)
            ok = (
                index.shape == ()
                and np.issubdtype(index.dtype, np.integer)
                and 0 <= int(index) < self.n_modes
                and params.shape[0] in sizes
                and 0.0 <= params[0] <= 1.0
                and (params.shape[0] == 1 or -1.0 <= params[1] <= 1.0)
            )
        except (TypeError, ValueError):
            ok = False
        if not ok:
            what = (
                "(fraction in [0, 1], null_motion in [-1, 1]) as an array of shape (2,)"
                if self.redundancy
                else "switching fraction in [0, 1] as an array of shape (1,)"
            )
            raise ValueError(
                f"invalid action {action!r}: expected an element of {self.action_space} (mode "
                f"index in 0..{self.n_modes - 1}, {what} of any float dtype)"
            )
        return int(index), float(params[0]), float(params[1]) if len(params) == 2 else 0.0

    def fraction_for(self, t_next: float) -> float:
        """The switching fraction ``u`` that gives the next switching time ``t_next``.

        Inverse of the rule in the class docstring; ``t_next >= t_goal`` gives 1. The final-segment
        rule may still move a time within ``min_segment`` of ``t_goal`` to ``t_goal``.

        Raises:
            ValueError: if ``t_next`` is not after ``t + min_segment`` (up to 1 us).
        """
        t, T, dmin = self.t, self.task.t_goal, self.min_segment
        if math.isfinite(t_next) and t_next >= T:  # always a choice (after a late touch too)
            return 1.0
        if not math.isfinite(t_next) or t_next < t + dmin - 1e-6:
            raise ValueError(f"t_next={t_next} must be >= t + min_segment = {t + dmin:.6f}")
        span = T - t - dmin
        return 1.0 if span <= 0 or t_next >= T else min(max((t_next - t - dmin) / span, 0.0), 1.0)

    # ------------------------------------------------------------------ the pipeline
    def _plan_segment(
        self, mode: ContactMode, t_next: float, null_motion: float, info: dict
    ) -> tuple[PlanResult | None, str, FailureCode]:
        """Check the mode at ``t_j`` ((22)-(28), eq. 32), solve the segment, test the torques."""
        failure, code = self.mode_refusal(mode)
        if failure:
            return None, failure, code
        kwargs = self._polynomial(t_next)
        if self.redundancy:
            kwargs["null_motion"] = null_motion
        if self._may_stop(t_next):
            kwargs["on_event"] = "stop"
        plan = solve_segment(
            self.task,
            mode,
            self.t,
            t_next,
            self.theta,
            self.theta_dot,
            self._segment_settings(mode, t_next),
            segment_index=len(self.segments),
            **kwargs,
        )
        info["planned_cost"] = plan.cost
        info["contact_events"] = tuple(
            f"t={e.time:.3f} link {e.link} touched: the segment stops, contacts {e.contacts_after}"
            if e.ends_segment
            else f"t={e.time:.3f} link {e.link} joined {e.joined_as} -> {e.mode_after}"
            for e in plan.events
        )
        released = released_link(action_index(mode, self.contacts))
        retouch = [
            e for e in plan.events if e.link == released and e.time <= self.t + 1.5 * self.task.dt
        ]
        if retouch:
            info.update(failure_time=float(retouch[0].time), failure_link=released)
            return (
                plan,
                f"link {released} released at t={self.t:.3f} does not leave the object: it "
                f"touches again at once (normal velocity {retouch[0].normal_velocity:.3g} m/s)",
                FailureCode.RELEASE_REFUSED,
            )
        if not plan.feasible:
            f = plan.failure
            where = "" if f.link is None else f" (link {f.link})"
            info.update(failure_time=float(f.time), failure_link=-1 if f.link is None else f.link)
            return plan, f"{f.condition}{where} at t={f.time:.3f}", FailureCode(f.code)
        peak = float(np.abs(plan.tau).max()) if len(plan.tau) else 0.0
        if peak > self.torque_limit:
            first = int(np.argmax(np.abs(plan.tau).max(axis=1) > self.torque_limit))
            info["failure_time"] = float(plan.t[first])
            return (
                plan,
                (f"torque {peak:.1f} N m exceeds torque_limit {self.torque_limit}"),
                FailureCode.TORQUE_LIMIT,
            )
        return plan, "", FailureCode.NONE

    def mode_refusal(self, mode: ContactMode | str) -> tuple[str, FailureCode]:
        """Why ``mode`` cannot start now (``("", NONE)`` if it can): (22)-(28) and eq. 32 at the
        current state (moving: after the mode's inelastic touch), then the switch rule. The
        verdict of :meth:`action_masks` and of :meth:`step`'s check, mode by mode. With
        ``feedback="fallback"`` a mode refused at the measured state is admitted when the
        model's planned state admits it."""
        mode = ContactMode.parse(mode)
        why, code = self._refusal(mode)
        if why and self._can_fall_back():
            with self._planned_start():
                if not self._refusal(mode)[0]:
                    return "", FailureCode.NONE
        return why, code

    def _can_fall_back(self) -> bool:
        """Whether a refusal at the measured state may fall back to the planned one."""
        return (
            self.feedback == "fallback"
            and self._measured is not None
            and self._planned_joints is not None
        )

    def _start_from_plan(self) -> tuple:
        """Start the next segment from the model's planned state instead of the measured one
        (``feedback="fallback"``); returns the measured start ``(measured, theta, theta_dot)``."""
        measured = (self._measured, self.theta, self.theta_dot)
        self._measured = None
        self.theta, self.theta_dot = (a.copy() for a in self._planned_joints)
        return measured

    @contextlib.contextmanager
    def _planned_start(self):
        """The model's planned state as the decision's start while the block runs."""
        measured = self._start_from_plan()
        try:
            yield
        finally:
            self._measured, self.theta, self.theta_dot = measured

    def _refusal(self, mode: ContactMode) -> tuple[str, FailureCode]:
        """:meth:`mode_refusal` at the current start state alone."""
        try:
            released = released_link(action_index(mode, self.contacts))
        except ValueError as exc:
            return f"mode {mode} at t={self.t:.3f}: {exc}", FailureCode.INCONSISTENT_MODE
        if released is not None and not self.release:
            return (
                f"mode {mode} at t={self.t:.3f} releases link {released}: contacts never break "
                "(release=False)",
                FailureCode.INCONSISTENT_MODE,
            )
        if not self._moving:
            report = check_feasibility(mode=mode, **self._check_args())
        else:
            q, q_dot, q_ddot = self._object_state()
            theta_dot = self.theta_dot
            if self._touch is not None:
                theta_dot, _ = inelastic_touch(self.task, mode, q, q_dot, self.theta, theta_dot)
            report = check_feasibility(
                self.task, q, self.theta, mode, q_dot, theta_dot, q_ddot,
                settings=self.solver_settings, forces=self.mask_forces,
            )  # fmt: skip
        if not report.feasible:
            return (
                f"mode {mode} infeasible at t={self.t:.3f}: {report.condition}",
                FailureCode(report.code),
            )
        if self._moving:
            why = switch_refusal(self.mode, mode, self._end_slip, release=self.release)
            if why is not None:
                return (
                    f"switch {self.mode} -> {mode} refused at t={self.t:.3f}: {why}",
                    FailureCode.SWITCH_REFUSED,
                )
        return "", FailureCode.NONE

    def _polynomial(self, t_next: float) -> dict:
        """The object polynomial of the segment to ``t_next`` (``solve_segment`` arguments).

        After a stopping touch, the stopped segment's polynomial (the touch's continuation);
        with ``switch_on_move``, the nominal line's velocities at interior switches; at a
        measured start (``feedback="closed"``) the same segment's end, reached from the
        measured pose, velocity and acceleration at ``t`` (docs/modeling.md §6). Else the
        rest-to-rest segment of eq. 29-30 (no arguments).
        """
        kwargs: dict = {}
        if self._touch is not None:  # continue the stopped segment's polynomial from the touch
            poly = self._poly
            kwargs.update(
                q_start=poly.q_a, q_end=poly.q_b, t_a=poly.t_a, t_b=poly.t_b,
                v_start=poly.v_a, v_end=poly.v_b, a_start=poly.a_a, touch=True,
            )  # fmt: skip
        elif self.switch_on_move:
            v_a, v_b = switch_velocities(
                self.task.q_start, self.task.q_goal, self.task.t_goal, self.t, t_next
            )
            kwargs.update(v_start=v_a, v_end=v_b)
        if self._measured is not None:  # the closed loop: from the world's state to that end
            m = self._measured
            kwargs.update(q_start=m.q, v_start=m.q_dot, a_start=m.q_ddot, t_a=self.t)
        return kwargs

    def _segment_settings(self, mode: ContactMode, t_next: float) -> SolverSettings:
        """The solver settings of the segment to ``t_next``: the env's, and at a measured start
        a gap tolerance grown by what the stabilisation may still show of the measured gap.

        With Baumgarte's ``g'' + 2 lam g' + lam^2 g = 0`` on a contact row from gap ``g_0`` and
        rate ``v_N``, ``|g(t)| <= |g_0| + |v_N| / (e lam)`` (``|g_0| + |v_N| (t_next - t)``
        without stabilisation); the tolerance is ``gap_tol`` plus the largest such bound over
        the mode's contacts (docs/modeling.md §5), so that the measured gap is closed, not
        refused.
        """
        if self._measured is None:
            return self.solver_settings
        m = self._measured
        C = contact_records(self.task.packed(), m.q, m.q_dot, self.theta, self.theta_dot)
        lam = self.solver_settings.baumgarte
        rate = 1.0 / (math.e * lam) if lam > 0 else t_next - self.t
        bound = max(
            (abs(C[k, CF_GAP]) + abs(C[k, CF_VN]) * rate for k in mode.contacts), default=0.0
        )
        return dataclasses.replace(
            self.solver_settings, gap_tol=self.solver_settings.gap_tol + float(bound)
        )

    def start_residuals(self) -> tuple[float, float]:
        """The model's contact-row residuals at the state the next decision starts from.

        Returns:
            ``(gap, slip)``: the largest ``|gap|`` [m] over the links in contact and the
            largest relative tangential speed ``|v_T|`` [m/s] over the rolling ones, at the
            measured state in closed loop (what the Baumgarte stabilisation closes), at the
            model's planned state in open loop.
        """
        q, q_dot, _ = self._object_state()
        C = contact_records(self.task.packed(), q, q_dot, self.theta, self.theta_dot)
        gap = max((abs(C[k, CF_GAP]) for k in self.contacts), default=0.0)
        rolling = [k for k in self.mode.contacts if self.mode.text[k] == "R"]
        slip = max((abs(C[k, CF_VT]) for k in rolling), default=0.0)
        return float(gap), float(slip)

    def _may_stop(self, t_next: float) -> bool:
        """Whether the segment ends at a touch (``event_rule="decide"``): only when a decision is
        left for its continuation and, if that ends before ``t_goal``, one more after it."""
        if self.event_rule != "decide":
            return False
        left = self.max_decisions - self.decisions - 1
        return left >= (1 if t_next >= self.task.t_goal else 2)

    def _advance(self, plan: PlanResult, outcome: SegmentOutcome, t_next: float) -> None:
        """Book the executed segment: the measured world, and the state the next decision
        starts from: the plan's (open loop) or the measured one (closed loop, PyBullet)."""
        self.segments.append(Segment(plan, outcome.execution))
        self.q_measured = outcome.q
        self.theta_measured = outcome.theta
        self.theta_dot_measured = outcome.theta_dot
        measured = outcome.measured if self.feedback != "open" else None
        self._planned_joints = (plan.theta[-1].copy(), plan.theta_dot[-1].copy())
        self._measured = measured
        if measured is None:
            self.theta = plan.theta[-1].copy()
            self.theta_dot = plan.theta_dot[-1].copy()
        else:
            self.theta = measured.theta.copy()
            self.theta_dot = measured.theta_dot.copy()
        self.mode = ContactMode(plan.modes[-1])
        self._end_slip = np.nan_to_num(plan.slip_velocity[-1])
        if plan.stopped:  # the touch time, the object moving on the segment's polynomial
            self.t = float(plan.t[-1])
            self._touch = plan.stop_events
            self._poly = plan.polynomials[-1]
            self._contacts_after = plan.contacts_after
        else:
            self.t = t_next
            self._touch = None
            self._poly = None
            self._contacts_after = ()
        self._update_contact_positions()

    # ------------------------------------------------------------------ the moving state
    @property
    def contacts(self) -> tuple[int, ...]:
        """The links in contact now: the mode's, plus a link that has just touched (its mode is
        the next decision, ``event_rule="decide"``)."""
        return self._contacts_after if self._touch is not None else self.mode.contacts

    @property
    def _moving(self) -> bool:
        return self._touch is not None or (
            self.switch_on_move and 1e-12 * self.task.t_goal < self.t < self.task.t_goal
        )

    def _object_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The object's ``(q, q_dot, q_ddot)`` the next decision starts from: the measured one
        in closed loop; else the model's, on the stopped segment's polynomial after a touch, on
        the nominal line (with its velocity on the move) at a switch."""
        if self._measured is not None:
            m = self._measured
            return m.q, m.q_dot, m.q_ddot
        if self._touch is not None:
            return self._poly.state(self.t)
        q_dot = np.zeros(3)
        if self._moving:
            q_dot, _ = switch_velocities(
                self.task.q_start, self.task.q_goal, self.task.t_goal, self.t, self.task.t_goal
            )
        return self.q_nominal, q_dot, np.zeros(3)

    def _touch_text(self) -> str:
        links = ", ".join(str(e.link) for e in self._touch)
        return (
            f"t={self.t:.3f} link {links} touched; contacts now {list(self._contacts_after)}: "
            f"the next decision chooses their mode and continues to t={self._poly.t_b:.3f}"
        )

    def _at_goal(self) -> bool:
        err = np.asarray(self.task.q_goal) - self.q_measured
        return bool(
            np.hypot(err[0], err[1]) <= self.goal_tolerance[0]
            and abs(err[2]) <= self.goal_tolerance[1]
        )

    # ------------------------------------------------------------------ set-up helpers
    @staticmethod
    def _obs_bounds() -> tuple[np.ndarray, np.ndarray]:
        hi = np.ones(OBS_SIZE, dtype=np.float32)
        lo = np.zeros(OBS_SIZE, dtype=np.float32)
        lo[2:8] = -1.0
        hi[4], lo[4] = np.pi, -np.pi
        hi[7], lo[7] = np.pi, -np.pi
        hi[8:12], lo[8:12] = np.pi, -np.pi
        hi[12:16], lo[12:16] = 20.0, -20.0
        return lo, hi

    @staticmethod
    def _check_options(options: dict | None) -> dict:
        """The reset options, validated before anything changes."""
        options = dict(options or {})
        unknown = set(options) - {"task_family", "task_seed", "task", "grasp"}
        if unknown:
            raise ValueError(
                f"unknown reset options {sorted(unknown)}; expected task_family, task_seed or "
                "task (with an optional grasp)"
            )
        if "grasp" in options:
            g = options["grasp"]
            if "task" not in options:
                raise ValueError("options['grasp'] needs options['task'] (the grasp of that task)")
            if not isinstance(g, (Grasp, GraspCandidate)):
                raise ValueError(
                    "options['grasp'] must be a Grasp or GraspCandidate of wag_gym.grasp, "
                    f"got {type(g).__name__}"
                )
        if options.get("task_family", "default") not in _TASK_FAMILIES:
            raise ValueError(
                "task_family must be 'default', 'random' or 'dexterous', got "
                f"{options['task_family']!r}"
            )
        if "task" in options and not isinstance(options["task"], TaskParams):
            raise ValueError(
                f"options['task'] must be a TaskParams, got {type(options['task']).__name__}"
            )
        n = options.get("task_seed", 0)
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise ValueError(f"options['task_seed'] must be an integer >= 0, got {n!r}")
        return options

    def _choose_task(self, options: dict) -> tuple[TaskParams, Grasp]:
        """The episode's task and its initial grasp (raises before any state changes)."""
        from wag_gym.envs.task_family import (
            dexterous_split,
            dexterous_task,
            sample_task,
            seeded_task,
        )

        if "task" in options:
            grasp = options.get("grasp")
            return options["task"], grasp if grasp is not None else initial_grasp(options["task"])
        family = options.get("task_family", self.task_family)
        if "task_seed" in options:
            n = int(options["task_seed"])
            return dexterous_task(n) if family == "dexterous" else seeded_task(n)
        if family == "dexterous":
            pool = dexterous_split("train")[: self.task_pool]
            return dexterous_task(pool[int(self.np_random.integers(len(pool)))])
        if family == "random":
            if self.task_pool:
                return seeded_task(int(self.np_random.integers(self.task_pool)))
            return sample_task(self.np_random)
        return self._base_task, initial_grasp(self._base_task)

    def _reset_state(self) -> None:
        self.t = 0.0
        self.decisions = 0
        self.theta = self.grasp.theta.copy()
        self.theta_dot = np.zeros(4)
        self.mode = ContactMode(
            "".join("R" if k in self.task.initial_contacts else "-" for k in range(4))
        )
        self.q_measured = np.asarray(self.task.q_start, dtype=float).copy()
        self.theta_measured = self.theta.copy()
        self.theta_dot_measured = np.zeros(4)
        self.contact_positions = np.zeros(4)
        self.episode_cost = 0.0
        self.segments: list[Segment] = []
        self._touch = None  # the stopping touch's events, when the next decision continues
        self._poly: SegmentPolynomial | None = None
        self._contacts_after: tuple[int, ...] = ()
        self._end_slip = np.zeros(4)
        # the measured state the next decision starts from (closed loop), else None
        self._measured: MeasuredState | None = None
        # the joints' planned end state of the last segment (the fallback's start), else None
        self._planned_joints: tuple[np.ndarray, np.ndarray] | None = None

    def _check_args(self) -> dict:
        """Arguments of the feasibility checks at the current switching time (object at rest;
        in closed loop at the measured state)."""
        args = {
            "task": self.task,
            "q": self.q_nominal,
            "theta": self.theta,
            "theta_dot": self.theta_dot,
            "settings": self.solver_settings,
            "forces": self.mask_forces,
        }
        if self._measured is not None:
            m = self._measured
            args.update(q=m.q, q_dot=m.q_dot, q_ddot=m.q_ddot)
        return args

    def _next_time(self, frac: float) -> float:
        if self._touch is not None:  # a continuation keeps the stopped segment's end
            return float(self._poly.t_b)
        t, T, dmin = self.t, self.task.t_goal, self.min_segment
        t_next = t + dmin + frac * max(T - t - dmin, 0.0)
        if T - t_next < dmin or self.decisions + 1 >= self.max_decisions:
            t_next = T
        return float(min(t_next, T))

    def _update_contact_positions(self) -> None:
        mode, q = self.mode, self._object_state()[0]
        if self._touch is not None:  # the new link's position (its mode is not chosen yet)
            mode = ContactMode("".join("R" if k in self.contacts else "-" for k in range(4)))
        mm = mode_matrices(self.task, q, self.theta, mode, settings=self.solver_settings)
        self.contact_positions = np.array(
            [
                mm.contact_positions[k] / self.task.link_length if mode.text[k] != "-" else 0.0
                for k in range(4)
            ]
        )

    def observe(self) -> np.ndarray:
        """The observation of the current state: what the last :meth:`reset` or :meth:`step`
        returned (a search on :meth:`planning_copy` reads it after :meth:`restore`)."""
        return self._observation()

    def _observation(self) -> np.ndarray:
        T = self.task.t_goal
        q = self.q_measured
        goal = np.asarray(self.task.q_goal)
        onehot = np.zeros((4, 3))
        for k, c in enumerate(self.mode.text):
            onehot[k, "-RS".index(c)] = 1.0
        wrapped = (self.theta_measured + np.pi) % (2 * np.pi) - np.pi
        obs = np.concatenate(
            [
                [self.t / T, (T - self.t) / T],
                q,
                goal - q,
                wrapped,
                self.theta_dot_measured,
                [k in self.contacts for k in range(4)],
                np.clip(self.contact_positions, 0.0, 1.0),
                onehot.ravel(),
                [self.decisions / self.max_decisions],
            ]
        ).astype(np.float32)
        obs = np.nan_to_num(obs, nan=0.0)
        return np.clip(obs, self.observation_space.low, self.observation_space.high)

    def _info(self, **overrides) -> dict:
        info = {
            "t": self.t,
            "mode": str(self.mode),
            "switch_time": self.t,
            "decisions": self.decisions,
            "physics": self.physics,
            "cost": 0.0,
            "planned_cost": 0.0,
            "penalty": 0.0,
            "episode_cost": self.episode_cost,
            "feasible": True,
            "failure": "",
            "failure_code": 0,
            "pose_error_mm": 0.0,
            "pose_error_deg": 0.0,
            "max_pose_error_mm": 0.0,
            "contact_events": (),
            "new_contacts_measured": (),
            "contacts_measured": (),
            "feedback": self.feedback,
            "fallback": False,
            "plant": {} if self.plant is None else self.plant.as_dict(),
            "start_gap": 0.0,
            "start_slip": 0.0,
            "is_success": False,
            "touch": "",
            "null_motion": 0.0,
            "failure_time": self.t,
            "failure_link": -1,
        }
        info.update(overrides)
        return info
