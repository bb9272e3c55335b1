"""Execute a planned segment in PyBullet: planned torques as feedforward plus PD tracking.

At every physics step ``i`` (the plan's instants are the physics steps, both ``task.dt``) the
applied joint torque is

    tau = tau_plan(t_i) + K_p (theta_plan(t_i) - theta) + K_d (theta_dot_plan(t_i) - theta_dot),

held for one step (with :class:`TorqueNoise`, a mismatched plant's actuators apply
``tau (1 + s_rel e_1) + s_abs e_2`` with ``e_1``, ``e_2`` standard normal per joint and step).

Gains (defaults ``K_p = 150 N m/rad``, ``K_d = 3 N m s/rad``): a finger
link about its joint has an inertia of about ``m l^2 / 3 + I ~ 0.05 kg m^2`` (link 1 with the
distal link folded on: up to ~0.1), so ``K_p`` gives a natural frequency of 40-55 rad/s (6-9 Hz,
well above the plan's motion, well below the 1 kHz step: ``omega dt ~ 0.05``) and ``K_d`` a
damping ratio of ~0.7-1. The feedforward does the work; the PD terms only absorb the mismatch
between the rigid model and Bullet's soft, iterative contacts, so they add little to the
torque cost (measured by ``tests/test_scene.py`` and ``python -m experiments.speed.env``).

**Object-pose feedback** (``object_gain`` ``g > 0``; default 0, the plain joint tracking above).
The joint PD alone holds the joints on the plan while Bullet's soft contacts let the object
creep from it: on the dexterous tier's train split, 5 of the 11 PyBullet failures of the joint
tracking alone end 1.3-4.2 deg off the goal angle (the tolerance is 1 deg) and the others drift
or lose a contact (``results/object_feedback_gain``, g = 0). With ``g > 0`` the references
follow the object instead: every step, with the measured object pose ``q`` and velocity
``q_dot`` and the plan's mode,

    theta_plan += g dtheta(q_plan - q),   theta_dot_plan += g dtheta(q_dot_plan - q_dot),

where ``dtheta(dq)`` is the joint motion that carries the mode's contacts with the object motion
``dq`` (:func:`~wag_gym.mechanics.instant.joint_motion_for_object_motion`: ``J_A dtheta =
G_A^T dq``, the contact rows of eq. 15/18 at the measured state). So the fingers push the object
back toward the plan through the same contacts the plan uses, with the PD gains as the
stiffness (``g K_p`` per unit of object error mapped to the joints). The project's feedback runs
use ``g = 4``, the smallest gain with the most successes on the dexterous tier's train split
(``experiments/configs/object_feedback_gain.yaml``, ``results/object_feedback_gain``).

**Integral action** (``object_integral_gain`` ``g_I > 0`` [1/s], with ``g > 0``). Under a
drawn plant (a heavier object, less friction, :mod:`wag_gym.envs.mismatch`) the proportional
feedback above leaves a persistent pose error, as proportional feedback does against a steady
disturbance: on the tier's held-out mismatch episodes a plan can end 1.0-1.2 deg off the goal
against the 1 deg tolerance (``results/closed_loop_feedback``). The integral of the pose error
within the segment, ``E(t) = sum_{t_i <= t} (q_plan - q) dt``, joins the references' offsets:

    theta_plan += dtheta(g (q_plan - q) + g_I E),
    theta_dot_plan += dtheta(g (q_dot_plan - q_dot) + g_I (q_plan - q)),

the second the rate of the first with ``dtheta`` held. ``E`` starts at zero with every
segment: a segment planned from PyBullet's measured state (the closed loop) starts without
error, and the integral of the last plan's error would push the object off the new one. With
``g_I = 0`` (default) the feedback is the proportional one above, bit for bit.

With ``object_integral_last_only`` the integral acts only in the plan's last segment, the one
that ends at ``t_goal``, where the goal error is measured; every earlier segment runs the
proportional feedback. On the held-out mismatch episodes the integral in every segment removed
the agents' goal misses but lost about twice as many episodes to lost contacts, some of them in
segments long before the goal (``results/closed_loop_integral``); this keeps the push for the
segment whose end is judged.

**Contact feedback** (``contact_gain`` ``g_c > 0`` [1/s], with ``g > 0``; beyond the paper). A
plant whose links are thinner than the model's (the drawn link radius, up to 2 mm,
:mod:`wag_gym.envs.mismatch`) puts a link that the plan has touching a gap away from the
object: the joint PD holds it on the model's angles, and the contact is lost. That is the
failure the feedback above does not reach (``results/closed_loop_integral``: lost contacts are
most of the held-out agents' failures). The contact feedback integrates, for each link of the
plan's mode, its measured separation from the object, ``d_k = max(distance_k, 0)`` (Bullet's
closest points, at most ``contact_search`` away), ``S_k = sum d_k dt``, and closes it through
the mode's normal rows with the object held:

    theta_plan += dtheta_c(g_c S),   theta_dot_plan += dtheta_c(g_c d),

where ``dtheta_c(b)`` solves ``J_A dtheta = b`` with ``b`` on the normal rows and zero on the
tangential ones (:func:`~wag_gym.mechanics.instant.joint_motion_for_gap_closure`; the normal
row is the gap's rate, eq. 15). A touching link adds nothing, so ``S_k`` holds the offset that
brought it to the object. Unlike ``E``, ``S`` persists from segment to segment (the plant's
geometry does not change at a switch) while the link stays in the mode, and restarts at zero
when the link leaves it or the episode starts. With ``g_c = 0`` (default) the execution is the
one above, bit for bit.

**Squeeze relief** (``force_gain`` ``g_f > 0`` [m/(N s)], with ``g_c > 0``; beyond the paper).
Bullet is not the rigid model even without a mismatch: in the open loop (each segment planned
from the model's own end state) the object creeps from the plan, the joint PD holds the links
on the model's angles against it, and the links press harder than the plan's normal forces
(``tests/test_object_feedback.py``): the torque cost grows segment by segment
(``results/segment_costs``). The relief integrates, for each touching link of the mode, its
measured normal force's excess over the plan's, ``F_k = sum (f_k - f_plan,k) dt`` (Bullet's
contact points), and opens it through the same normal rows:

    theta_plan += dtheta_c(g_c S - g_f F),   theta_dot_plan += dtheta_c(g_c d - g_f (f - f_plan)).

``F`` is carried and restarted as ``S``. With ``g_f = 0`` (default) the execution is the one
above, bit for bit. It buys the open loop's agreement with the plan at the price of the squeeze
that a drawn plant may need (``results/segment_costs_force``, ``results/force_gain_mismatch``).
So the relief can be **released**: once the measured object pose is farther from the plan than
``relief_position_limit`` or ``relief_angle_limit`` (a plant that does not follow the model), ``F``
drops to zero and the episode goes on with the contact feedback alone. Without limits (default)
the relief is never released.

**Damped least squares** (``feedback_damping`` ``lambda > 0`` [m], with ``g > 0``; beyond the
paper). Every ``dtheta`` above solves the mode's contact rows ``J_A``. Near a configuration
where ``J_A`` loses rank (e.g. a whole finger sliding on the object, the two links' normals
nearly dependent through its joints) the exact solution's gain ``1 / sigma`` along the
vanishing singular value ``sigma`` grows without bound: on one held-out mismatch draw of the
dexterous tier (task 54, ``results/segment_costs_singular``) ``sigma`` falls to 1.4e-4 m/rad
in a plan's last segment (0.084 in the one before), the applied torques reach 770 N m and the
segment costs 1550 more than planned, though the object still ends at the goal. With ``lambda`` the
solves are the damped least-squares ones (Nakamura and Hanafusa 1986, Wampler 1986; ``J_A
J_A^T + lambda^2 I`` for the Gram matrix,
:func:`~wag_gym.mechanics.instant.joint_motion_for_object_motion`): the gain is ``sigma /
(sigma^2 + lambda^2) <= 1 / (2 lambda)``, and a ``lambda`` well below the rows' singular values
elsewhere (0.084-0.17 m/rad in that episode's other segments) leaves those solves nearly exact.
With ``lambda = 0`` (default) the execution is the one above, bit for bit.

What is measured: the applied torques and their cost ``sum tau^T tau dt`` (eq. 31, rectangle rule
of the zero-order hold), the object and joint states at every step, and every ``contact_every``
steps the object pose error to the plan and the contact state of each link against the plan's
mode: touching or not (Bullet's contact points), sliding when the relative tangential velocity
at the contact, eq. 15 evaluated at the measured state, exceeds ``slip_threshold``; links that
touch while the plan has them free are reported as new contacts.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields

import numpy as np
import pybullet

from wag_gym.mechanics.contact import CF_VT, N_FIELDS, contact_kinematics
from wag_gym.mechanics.instant import gap_closure_motion, object_feedback_motion
from wag_gym.mechanics.inverse import PlanResult
from wag_gym.modes import NONE, ContactMode
from wag_gym.sim.scene import GraspScene

__all__ = [
    "ContactFeedbackState",
    "ExecutionSettings",
    "ExecutionResult",
    "TorqueNoise",
    "execute_plan",
]


@dataclass(frozen=True)
class ExecutionSettings:
    """Gains and tolerances of the PyBullet execution.

    Attributes:
        kp: Proportional gain [N m / rad].
        kd: Derivative gain [N m s / rad].
        contact_every: Sample the contacts every this many steps.
        slip_threshold: A contact with ``|v_T|`` above this [m/s] counts as sliding.
        lost_contact_steps: A link of the mode without contact for this many consecutive
            samples has lost its contact.
        position_tolerance: Object position error to the plan [m] beyond which execution fails.
        angle_tolerance: Object angle error to the plan [rad] beyond which execution fails.
        object_gain: Gain ``g`` [-] of the object-pose feedback (module docstring); 0 (default)
            tracks the planned joints alone.
        object_integral_gain: Gain ``g_I`` [1/s] of the feedback's integral action (module
            docstring); 0 (default) is none. Needs ``object_gain > 0``.
        object_integral_last_only: Integrate only in the plan's last segment (the one that
            ends at ``t_goal``); False (default) integrates in every segment. Needs
            ``object_integral_gain > 0``.
        contact_gain: Gain ``g_c`` [1/s] of the contact feedback (module docstring); 0
            (default) is none. Needs ``object_gain > 0``.
        contact_search: Distance [m] within which a link's separation from the object is
            measured; a link farther away counts as this far.
        force_gain: Gain ``g_f`` [m/(N s)] of the contact feedback's squeeze relief (module
            docstring); 0 (default) is none. Needs ``contact_gain > 0``.
        relief_position_limit: Object position error to the plan [m] beyond which the relief
            is released for the rest of the episode (module docstring); None (default): never.
        relief_angle_limit: The same for the object angle error [rad].
        feedback_damping: Damping ``lambda`` [m] of the feedback's joint motions (damped least
            squares, module docstring); 0 (default) solves the contact rows exactly. Needs
            ``object_gain > 0``.

    Raises:
        ValueError: for a gain, threshold or tolerance that is not a finite number in range, or
            a step count that is not an integer >= 1, or an integral gain without
            ``object_gain``, ``object_integral_last_only`` that is not a bool or is set
            without an integral gain, a contact gain without ``object_gain``, a force gain
            without a contact gain, a relief limit without a force gain or a damping without
            ``object_gain``.
    """

    kp: float = 150.0
    kd: float = 3.0
    contact_every: int = 10
    slip_threshold: float = 2e-3
    lost_contact_steps: int = 3
    position_tolerance: float = 0.01
    angle_tolerance: float = np.radians(5.0)
    object_gain: float = 0.0
    object_integral_gain: float = 0.0
    object_integral_last_only: bool = False
    contact_gain: float = 0.0
    contact_search: float = 0.005
    force_gain: float = 0.0
    relief_position_limit: float | None = None
    relief_angle_limit: float | None = None
    feedback_damping: float = 0.0

    def __post_init__(self) -> None:
        gains = (
            "kp", "kd", "object_gain", "object_integral_gain", "contact_gain", "force_gain",
            "feedback_damping",
        )  # fmt: skip
        for name in gains:
            _check_number(name, getattr(self, name), positive=False)
        for name in ("slip_threshold", "position_tolerance", "angle_tolerance", "contact_search"):
            _check_number(name, getattr(self, name), positive=True)
        for name in ("contact_every", "lost_contact_steps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"ExecutionSettings.{name} must be an integer >= 1, got {value!r}")
        if self.object_integral_gain > 0 and self.object_gain == 0:
            raise ValueError(
                f"ExecutionSettings.object_integral_gain={self.object_integral_gain!r} needs "
                f"object_gain > 0 (the integral acts through the object-pose feedback), got "
                f"object_gain={self.object_gain!r}"
            )
        if self.feedback_damping > 0 and self.object_gain == 0:
            raise ValueError(
                f"ExecutionSettings.feedback_damping={self.feedback_damping!r} needs object_gain > "
                f"0 (it damps the feedback's joint motions), got object_gain={self.object_gain!r}"
            )
        if self.contact_gain > 0 and self.object_gain == 0:
            raise ValueError(
                f"ExecutionSettings.contact_gain={self.contact_gain!r} needs object_gain > 0 (the "
                f"contact feedback uses its contact rows), got object_gain={self.object_gain!r}"
            )
        if self.force_gain > 0 and self.contact_gain == 0:
            raise ValueError(
                f"ExecutionSettings.force_gain={self.force_gain!r} needs contact_gain > 0 (the "
                f"squeeze relief is part of the contact feedback), got "
                f"contact_gain={self.contact_gain!r}"
            )
        for name in ("relief_position_limit", "relief_angle_limit"):
            if getattr(self, name) is not None:
                _check_number(name, getattr(self, name), positive=True)
                if self.force_gain == 0:
                    raise ValueError(
                        f"ExecutionSettings.{name}={getattr(self, name)!r} needs force_gain > 0 "
                        f"(it limits the squeeze relief), got force_gain=0"
                    )
        if not isinstance(self.object_integral_last_only, (bool, np.bool_)):
            raise ValueError(
                f"ExecutionSettings.object_integral_last_only must be True or False, got "
                f"{self.object_integral_last_only!r}"
            )
        if self.object_integral_last_only and self.object_integral_gain == 0:
            raise ValueError(
                "ExecutionSettings.object_integral_last_only=True needs object_integral_gain > 0 "
                "(it limits the integral action to the last segment), got object_integral_gain=0"
            )

    @classmethod
    def of(cls, value) -> ExecutionSettings:
        """Settings from None (the defaults), an :class:`ExecutionSettings` or a mapping of its
        fields (as a config file gives them, e.g. ``{"object_gain": 4.0}``).

        Raises:
            ValueError: for another type, an unknown field or a bad value.
        """
        if value is None:
            return cls()
        if isinstance(value, cls):
            return value
        if isinstance(value, Mapping):
            unknown = sorted(set(value) - {f.name for f in fields(cls)})
            if unknown:
                raise ValueError(
                    f"execution_settings has unknown fields {unknown}; expected some of "
                    f"{[f.name for f in fields(cls)]}"
                )
            return cls(**value)
        raise ValueError(
            f"execution_settings must be None, an ExecutionSettings or a mapping of its fields, "
            f"got {value!r}"
        )


def _check_number(name: str, value, positive: bool) -> None:
    ok = isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool)
    ok = ok and math.isfinite(value) and (value > 0 if positive else value >= 0)
    if not ok:
        bound = "> 0" if positive else ">= 0"
        raise ValueError(f"ExecutionSettings.{name} must be a finite number {bound}, got {value!r}")


@dataclass
class TorqueNoise:
    """Actuator noise of a mismatched plant (:mod:`wag_gym.envs.mismatch`).

    Attributes:
        relative: Standard deviation relative to the commanded torque.
        absolute: Standard deviation of the constant part [N m].
        rng: The generator of the episode's noise (advanced by every executed step).
    """

    relative: float
    absolute: float
    rng: np.random.Generator


@dataclass
class ExecutionResult:
    """What PyBullet did with a planned segment.

    Attributes:
        t: Times of the executed states (the plan's instants), shape (n,).
        q: Executed object pose, shape (n, 3); q_dot likewise.
        theta, theta_dot: Executed joint state, shape (n, 4).
        tau: Applied torques over ``[t_i, t_i+1)``, shape (n - 1, 4).
        cost: ``sum tau^T tau dt`` of the applied torques.
        position_error, angle_error: Per instant |planned - executed| object position [m] and
            angle [rad].
        touching, sliding: Per contact sample and link, shape (n_samples, 4), booleans.
        sample_index: Plan instant of each contact sample.
        failure: None, or a description ("lost contact on link k", "object drifted ...").
        failure_time: When it failed.
        new_contacts: Links that touched the object while the plan had them free (link, time).
        mode_mismatch: Per link, the fraction of samples where rolling/sliding disagreed with the
            plan's mode.
    """

    t: np.ndarray
    q: np.ndarray
    q_dot: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    tau: np.ndarray
    cost: float
    position_error: np.ndarray
    angle_error: np.ndarray
    touching: np.ndarray
    sliding: np.ndarray
    sample_index: np.ndarray
    failure: str | None = None
    failure_time: float | None = None
    new_contacts: list[tuple[int, float]] = field(default_factory=list)
    mode_mismatch: np.ndarray = field(default_factory=lambda: np.zeros(4))

    @property
    def final_position_error(self) -> float:
        return float(self.position_error[-1])

    @property
    def final_angle_error(self) -> float:
        return float(self.angle_error[-1])


@dataclass
class ContactFeedbackState:
    """The contact feedback's integrators, carried from segment to segment of an episode.

    Attributes:
        separation: ``S`` per link [m s] (module docstring, contact feedback).
        squeeze: ``F`` per link [N s] (squeeze relief).
        released: The object has left the relief's limits: no relief for the rest of the
            episode.
    """

    separation: np.ndarray = field(default_factory=lambda: np.zeros(4))
    squeeze: np.ndarray = field(default_factory=lambda: np.zeros(4))
    released: bool = False


def execute_plan(
    scene: GraspScene,
    plan: PlanResult,
    settings: ExecutionSettings | None = None,
    noise: TorqueNoise | None = None,
    state: ContactFeedbackState | None = None,
) -> ExecutionResult:
    """Run ``plan`` (one or more segments, already computed by the model) in ``scene``.

    The scene must hold the state the plan starts from (the caller resets it at the episode's
    start and keeps stepping it segment after segment). Duplicate instants at switching times
    are skipped.

    Args:
        scene: The PyBullet scene, at the plan's start.
        plan: The model's plan (:func:`~wag_gym.mechanics.inverse.evaluate_plan` or a segment).
        settings: Gains and tolerances.
        noise: The actuators' torque noise (None: the applied torque is the commanded one).
        state: The contact feedback's integrators, carried from segment to segment and
            advanced in place (None: from zero).

    Returns:
        The :class:`ExecutionResult`; it stops at the first failure.
    """
    s = settings or ExecutionSettings()
    keep = np.ones(len(plan.t), dtype=bool)
    keep[1:] = np.diff(plan.t) > 0.5 * scene.task.dt
    idx = np.nonzero(keep)[0]
    n = len(idx)
    dt = scene.task.dt
    p = scene.task.packed()
    rec = np.zeros(N_FIELDS)
    # plain Python lists in the loop: numpy's per-call overhead exceeds a physics step here
    ff, ref, ref_d = plan.tau[idx].tolist(), plan.theta[idx].tolist(), plan.theta_dot[idx].tolist()
    states: list[tuple] = []
    applied: list[list[float]] = []
    samples, touching, sliding = [], [], []
    mismatch = np.zeros(4)
    missing = np.zeros(4, dtype=int)
    failure = None
    failure_time = None
    new_contacts: list[tuple[int, float]] = []
    seen_new: set[int] = set()
    # bind the client's functions once: BulletClient.__getattr__ costs more than a physics step
    bc = scene.client
    get_states, motor, sim_step = bc.getJointStates, bc.setJointMotorControlArray, bc.stepSimulation
    get_contacts = bc.getContactPoints
    hand, obj, torque = scene.hand_id, scene.object_id, pybullet.TORQUE_CONTROL
    joints, obj_joints = [0, 1, 2, 3], [0, 1, 2]
    kp, kd = s.kp, s.kd
    gain = s.object_gain
    offset, offset_rate = [0.0] * 4, [0.0] * 4  # the object feedback's reference offsets
    integral = np.zeros(3)  # the integral action's E, from zero in every segment
    integrate_from = _integral_start(plan, s, scene.task.t_goal)
    if state is None:
        state = ContactFeedbackState()
    relief = s.force_gain > 0
    # the squeeze relief's plan normal forces and poses (its excess and its release)
    f_plan = plan.f_n[idx].tolist() if relief else None
    q_plan = plan.q[idx].tolist() if relief else None
    limit_p, limit_a = s.relief_position_limit, s.relief_angle_limit
    closest = bc.getClosestPoints
    codes_of = {m: ContactMode(m).codes for m in set(plan.modes)} if gain > 0 else {}
    records = np.zeros((4, N_FIELDS))
    if noise is not None:  # drawn for every step up front: the loop stays plain Python
        e = noise.rng.standard_normal((max(n - 1, 0), 8))
        noise_gain = (1.0 + noise.relative * e[:, :4]).tolist()
        noise_offset = (noise.absolute * e[:, 4:]).tolist()
    for j in range(n):
        i = idx[j]
        os_ = get_states(obj, obj_joints)
        hs = get_states(hand, joints)
        states.append((os_, hs))
        if j % s.contact_every == 0 or j == n - 1:
            q = np.array([st[0] for st in os_])
            q_dot = np.array([st[1] for st in os_])
            th = np.array([st[0] for st in hs])
            th_dot = np.array([st[1] for st in hs])
            touch = np.zeros(4, dtype=bool)
            for cp in get_contacts(bodyA=hand, bodyB=obj):
                touch[cp[3]] = True
            slide = np.zeros(4, dtype=bool)
            for k in np.flatnonzero(touch):  # the model's slip (eq. 15) at the measured state
                contact_kinematics(p, q, q_dot, th, th_dot, k, rec)
                slide[k] = abs(rec[CF_VT]) > s.slip_threshold
            samples.append(i)
            touching.append(touch)
            sliding.append(slide)
            mode = plan.modes[i]
            for k in range(4):
                if mode[k] == "-":
                    if touch[k] and k not in seen_new:
                        seen_new.add(k)
                        new_contacts.append((k, float(plan.t[i])))
                    continue
                missing[k] = 0 if touch[k] else missing[k] + 1
                if touch[k]:
                    mismatch[k] += (mode[k] == "S") != slide[k]
                if missing[k] >= s.lost_contact_steps and failure is None:
                    failure, failure_time = f"lost contact on link {k}", float(plan.t[i])
            err_p = float(np.hypot(q[0] - plan.q[i, 0], q[1] - plan.q[i, 1]))
            err_a = abs(q[2] - plan.q[i, 2])
            if failure is None and (err_p > s.position_tolerance or err_a > s.angle_tolerance):
                failure = (
                    f"object drifted from the plan by {1e3 * err_p:.1f} mm / "
                    f"{np.degrees(err_a):.2f} deg"
                )
                failure_time = float(plan.t[i])
        if failure is not None or j == n - 1:
            break
        if gain > 0:
            offset, offset_rate = _object_feedback(
                p,
                codes_of[plan.modes[i]],
                os_,
                hs,
                plan.q[i],
                plan.q_dot[i],
                s.object_gain,
                s.object_integral_gain if i >= integrate_from else 0.0,
                dt,
                integral,
                records,
                s.feedback_damping,
            )
            if relief and not state.released:
                qp, qm = q_plan[j], os_
                if (
                    limit_p is not None and math.hypot(qp[0] - qm[0][0], qp[1] - qm[1][0]) > limit_p
                ) or (limit_a is not None and abs(qp[2] - qm[2][0]) > limit_a):
                    state.released = True  # the contact feedback alone from here on
                    state.squeeze[:] = 0.0
            if s.contact_gain > 0:
                offset, offset_rate = _contact_feedback(
                    closest, hand, obj, codes_of[plan.modes[i]], s, dt, state, records,
                    offset, offset_rate, get_contacts, f_plan[j] if relief else None,
                )  # fmt: skip
        fj, rj, rdj = ff[j], ref[j], ref_d[j]
        forces = [
            fj[r] + kp * (rj[r] + offset[r] - hs[r][0]) + kd * (rdj[r] + offset_rate[r] - hs[r][1])
            for r in range(4)
        ]
        if noise is not None:
            forces = [forces[r] * noise_gain[j][r] + noise_offset[j][r] for r in range(4)]
        applied.append(forces)
        motor(hand, joints, torque, forces=forces)
        sim_step()
    last = len(states) - 1
    Q = np.array([[st[0] for st in o] for o, _ in states])
    QD = np.array([[st[1] for st in o] for o, _ in states])
    TH = np.array([[st[0] for st in h] for _, h in states])
    THD = np.array([[st[1] for st in h] for _, h in states])
    TAU = np.array(applied).reshape(-1, 4)
    scene.apply_torques(TAU[last - 1] if last > 0 else np.zeros(4))  # the hold after the segment
    m = last + 1
    t = plan.t[idx[:m]]
    pos_err = np.hypot(Q[:m, 0] - plan.q[idx[:m], 0], Q[:m, 1] - plan.q[idx[:m], 1])
    ang_err = np.abs(Q[:m, 2] - plan.q[idx[:m], 2])
    n_samples = max(len(samples), 1)
    return ExecutionResult(
        t=t,
        q=Q[:m],
        q_dot=QD[:m],
        theta=TH[:m],
        theta_dot=THD[:m],
        tau=TAU[:last],
        cost=float(np.sum(TAU[:last] ** 2) * dt),
        position_error=pos_err,
        angle_error=ang_err,
        touching=np.array(touching).reshape(-1, 4),
        sliding=np.array(sliding).reshape(-1, 4),
        sample_index=np.array(samples, dtype=int),
        failure=failure,
        failure_time=failure_time,
        new_contacts=new_contacts,
        mode_mismatch=mismatch / n_samples,
    )


def _contact_feedback(
    closest, hand, obj, codes, settings, dt, state, records, offset, offset_rate,
    contacts=None, f_plan=None,
):  # fmt: skip
    """The contact feedback's terms (module docstring) added to the reference offsets: each mode
    link's measured separation ``d_k`` integrated into ``state.separation`` (in place; zeroed
    for the links outside the mode) and closed through the normal rows of ``records`` (the
    contact records :func:`_object_feedback` filled at this measured state). With
    ``force_gain > 0`` and the relief not released, also each touching mode link's normal-force
    excess over the plan's ``f_plan`` (Bullet's contact points from ``contacts``), integrated
    into ``state.squeeze`` (in place, zeroed as the separation) and relieved through the same
    rows."""
    separation, squeeze = state.separation, state.squeeze
    gain, cap = settings.contact_gain, settings.contact_search
    d = np.zeros(4)
    for k in range(4):
        if codes[k] == NONE:
            separation[k] = 0.0
            continue
        points = closest(bodyA=hand, bodyB=obj, distance=cap, linkIndexA=k)
        d[k] = max(min((cp[8] for cp in points), default=cap), 0.0)
        separation[k] += d[k] * dt
    closure, rate = gain * separation, gain * d
    if settings.force_gain > 0 and not state.released:
        f_n = np.zeros(4)
        for cp in contacts(bodyA=hand, bodyB=obj):
            f_n[cp[3]] += cp[9]  # the link's normal force, summed over its contact points
        excess = np.zeros(4)
        for k in range(4):
            if codes[k] == NONE:
                squeeze[k] = 0.0
                continue
            if f_n[k] > 0:  # a touching link; a separated one is the gap term's
                excess[k] = f_n[k] - f_plan[k]
            squeeze[k] += excess[k] * dt
        closure = closure - settings.force_gain * squeeze
        rate = rate - settings.force_gain * excess
    c, c_rate = gap_closure_motion(codes, records, closure, rate, settings.feedback_damping)
    return (
        [offset[r] + c[r] for r in range(4)],
        [offset_rate[r] + c_rate[r] for r in range(4)],
    )


def _integral_start(plan: PlanResult, settings: ExecutionSettings, t_goal: float) -> int:
    """The first plan instant at which the integral action integrates: 0 (every instant), or
    with ``object_integral_last_only`` the first instant of the plan's last segment when that
    segment ends at ``t_goal`` (else none: ``len(plan.t)``)."""
    if not settings.object_integral_last_only:
        return 0
    if plan.t[-1] < t_goal - 1e-9:
        return len(plan.t)
    return int(np.argmax(plan.segment == plan.segment[-1]))


def _object_feedback(
    p, codes, object_states, joint_states, q_plan, q_dot_plan, gain, gain_i, dt, integral, records,
    damping,
):  # fmt: skip
    """The reference offsets of the object-pose feedback (module docstring) at a measured state:
    ``g dtheta(q_plan - q)`` and ``g dtheta(q_dot_plan - q_dot)`` as lists (zero where
    ``J_A`` is singular), with the integral action's terms when ``g_I`` (``gain_i``) ``> 0``
    (``integral``, the segment's ``E``, is advanced in place); ``damping`` is
    ``feedback_damping``."""
    q = np.array([st[0] for st in object_states])
    q_dot = np.array([st[1] for st in object_states])
    th = np.array([st[0] for st in joint_states])
    th_dot = np.array([st[1] for st in joint_states])
    dq, dqd = q_plan - q, q_dot_plan - q_dot
    if gain_i > 0:  # g dtheta(dq + (g_I / g) E): the proportional path stays bit for bit at g_I 0
        integral += dq * dt
        dq, dqd = dq + (gain_i / gain) * integral, dqd + (gain_i / gain) * dq
    d, d_rate = object_feedback_motion(p, codes, q, q_dot, th, th_dot, dq, dqd, records, damping)
    return (gain * d).tolist(), (gain * d_rate).tolist()
