"""Execute a planned segment in PyBullet: planned torques as feedforward plus PD tracking.

At every physics step ``i`` (the plan's instants are the physics steps, both ``task.dt``) the
applied joint torque is

    tau = tau_plan(t_i) + K_p (theta_plan(t_i) - theta) + K_d (theta_dot_plan(t_i) - theta_dot),

held for one step. Gains (defaults ``K_p = 150 N m/rad``, ``K_d = 3 N m s/rad``): a finger
link about its joint has an inertia of about ``m l^2 / 3 + I ~ 0.05 kg m^2`` (link 1 with the
distal link folded on: up to ~0.1), so ``K_p`` gives a natural frequency of 40-55 rad/s (6-9 Hz,
well above the plan's motion, well below the 1 kHz step: ``omega dt ~ 0.05``) and ``K_d`` a
damping ratio of ~0.7-1. The feedforward does the work; the PD terms only absorb the mismatch
between the rigid model and Bullet's soft, iterative contacts, so they add little to the
torque cost (measured by ``tests/test_executor.py`` and the environment benchmark).

What is measured: the applied torques and their cost ``sum tau^T tau dt`` (eq. 31, rectangle rule
of the zero-order hold), the object pose against the plan at every step, and every
``contact_every`` steps the contact state of each link (touching or not; sliding when
``|v_T| > slip_threshold``) against the plan's mode, including links that touch while the plan
says they should not (new contacts).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pybullet

from wag_gym.mechanics.inverse import PlanResult
from wag_gym.sim.scene import GraspScene

__all__ = ["ExecutionSettings", "ExecutionResult", "execute_plan"]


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
    """

    kp: float = 150.0
    kd: float = 3.0
    contact_every: int = 10
    slip_threshold: float = 2e-3
    lost_contact_steps: int = 3
    position_tolerance: float = 0.01
    angle_tolerance: float = np.radians(5.0)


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


def execute_plan(
    scene: GraspScene, plan: PlanResult, settings: ExecutionSettings | None = None
) -> ExecutionResult:
    """Run ``plan`` (one or more segments, already computed by the model) in ``scene``.

    The scene must hold the state the plan starts from (the caller resets it at the episode's
    start and keeps stepping it segment after segment). Duplicate instants at switching times
    are skipped.

    Args:
        scene: The PyBullet scene, at the plan's start.
        plan: The model's plan (:func:`~wag_gym.mechanics.inverse.evaluate_plan` or a segment).
        settings: Gains and tolerances.

    Returns:
        The :class:`ExecutionResult`; it stops at the first failure.
    """
    s = settings or ExecutionSettings()
    keep = np.ones(len(plan.t), dtype=bool)
    keep[1:] = np.diff(plan.t) > 0.5 * scene.task.dt
    idx = np.nonzero(keep)[0]
    n = len(idx)
    dt = scene.task.dt
    Q = np.zeros((n, 3))
    QD = np.zeros((n, 3))
    TH = np.zeros((n, 4))
    THD = np.zeros((n, 4))
    TAU = np.zeros((max(n - 1, 0), 4))
    samples, touching, sliding = [], [], []
    mismatch = np.zeros(4)
    missing = np.zeros(4, dtype=int)
    failure = None
    failure_time = None
    new_contacts: list[tuple[int, float]] = []
    seen_new: set[int] = set()
    last = n - 1
    # bind the client's functions once: BulletClient.__getattr__ costs more than a physics step
    bc = scene.client
    get_states, motor, sim_step = bc.getJointStates, bc.setJointMotorControlArray, bc.stepSimulation
    hand, obj, torque = scene.hand_id, scene.object_id, pybullet.TORQUE_CONTROL
    joints, obj_joints = [0, 1, 2, 3], [0, 1, 2]
    for j, i in enumerate(idx):
        for r, st in enumerate(get_states(obj, obj_joints)):
            Q[j, r], QD[j, r] = st[0], st[1]
        for r, st in enumerate(get_states(hand, joints)):
            TH[j, r], THD[j, r] = st[0], st[1]
        err_p = np.hypot(*(Q[j, :2] - plan.q[i, :2]))
        err_a = abs(Q[j, 2] - plan.q[i, 2])
        if j % s.contact_every == 0 or j == n - 1:
            mode = plan.modes[i]
            touch = np.zeros(4, dtype=bool)
            slide = np.zeros(4, dtype=bool)
            for rec in scene.contacts():
                touch[rec.link] = True
                slide[rec.link] |= abs(rec.tangential_velocity) > s.slip_threshold
            samples.append(i)
            touching.append(touch)
            sliding.append(slide)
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
        if failure is None and (err_p > s.position_tolerance or err_a > s.angle_tolerance):
            failure = (
                f"object drifted from the plan by {1e3 * err_p:.1f} mm / "
                f"{np.degrees(err_a):.2f} deg"
            )
            failure_time = float(plan.t[i])
        if failure is not None or j == n - 1:
            last = j
            break
        tau = plan.tau[i] + s.kp * (plan.theta[i] - TH[j]) + s.kd * (plan.theta_dot[i] - THD[j])
        TAU[j] = tau
        motor(hand, joints, torque, forces=tau.tolist())
        sim_step()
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
