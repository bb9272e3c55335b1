"""The environment's physics: one small interface, two implementations.

A physics backend puts the world in a task's starting state, runs a planned segment (a
:class:`~wag_gym.mechanics.inverse.PlanResult` of the analytic model) and reports what happened
as a :class:`SegmentOutcome`: the measured end state, the cost of the torques actually applied
(eq. 31) and the failure, if any.

* :class:`ModelPhysics` (``physics="model"``): the analytic model is the world. The outcome is
  the plan itself (its end state, its planned cost); nothing can go wrong beyond the plan.
* :class:`PyBulletPhysics` (``physics="pybullet"``): the plan is executed in PyBullet
  (:func:`wag_gym.sim.executor.execute_plan`: planned torques as feedforward plus PD tracking);
  the outcome is what PyBullet measured, and a lost contact or a drift from the plan fails it.
  Its :attr:`SegmentOutcome.measured` is the world's state at the segment's end, which the
  env's closed loop (``feedback="closed"``) starts the next decision from. Given a
  :class:`~wag_gym.envs.mismatch.PlantDraw` at reset, the PyBullet plant differs from the model
  (mass, inertia, friction, link radius, joint damping, torque noise); the model never sees it.

Both can give a :class:`~wag_gym.sim.scene.GraspScene` at a state for rendering
(:meth:`Physics.scene_at`); the model builds one only when asked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from wag_gym.envs.mismatch import PlantDraw
from wag_gym.failures import FailureCode
from wag_gym.mechanics.inverse import PlanResult, SolverSettings, solve_segment
from wag_gym.modes import ContactMode
from wag_gym.task import TaskParams

__all__ = [
    "MeasuredState",
    "SegmentOutcome",
    "Physics",
    "ModelPhysics",
    "PyBulletPhysics",
    "make_physics",
]


@dataclass(frozen=True, eq=False)
class MeasuredState:
    """The world's state at a segment's end, as PyBullet measured it (the closed loop's start).

    Attributes:
        q: Object pose, shape (3,).
        q_dot: Object velocity, shape (3,).
        q_ddot: Object acceleration, shape (3,): the last physics step's velocity change over
            ``dt`` (the acceleration Bullet's semi-implicit Euler step integrated; zeros for a
            segment of one instant).
        theta: Joint angles, shape (4,).
        theta_dot: Joint velocities, shape (4,).
        contacts: The links with a Bullet contact point on the object at the end.
    """

    q: np.ndarray
    q_dot: np.ndarray
    q_ddot: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    contacts: tuple[int, ...]


@dataclass
class SegmentOutcome:
    """What the world did with a planned segment.

    Attributes:
        q: Measured object pose at the segment's end, shape (3,).
        theta: Measured joint angles at the end, shape (4,).
        theta_dot: Measured joint velocities at the end, shape (4,).
        cost: ``int tau^T tau dt`` of the torques actually applied (eq. 31) [N^2 m^2 s].
        failure: Description of the failure ("" when none).
        code: Its :class:`~wag_gym.failures.FailureCode` (``NONE`` when none).
        execution: PyBullet's :class:`~wag_gym.sim.executor.ExecutionResult` (None for the
            model).
        info: Extra ``info`` entries (PyBullet: pose errors, contacts measured).
        measured: The measured end state (PyBullet), None when the world is the model (its end
            state is the plan's).
    """

    q: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    cost: float
    failure: str = ""
    code: FailureCode = FailureCode.NONE
    execution: object | None = None
    info: dict = field(default_factory=dict)
    measured: MeasuredState | None = None


class Physics(Protocol):
    """The interface of a physics backend (see the module docstring)."""

    name: str

    def reset(
        self,
        task: TaskParams,
        theta: np.ndarray,
        mode: ContactMode,
        plant: PlantDraw | None = None,
    ) -> None:
        """Put the world in ``task``'s starting state with the hand at ``theta`` holding the
        object in ``mode``; ``plant`` is the episode's mismatch draw (None: the model's
        plant)."""

    def run(self, plan: PlanResult) -> SegmentOutcome:
        """Run one planned segment from the current state."""

    def scene_at(self, q: np.ndarray, theta: np.ndarray):
        """A :class:`~wag_gym.sim.scene.GraspScene` showing the state ``(q, theta)``."""

    def close(self) -> None:
        """Release the backend's resources; it can be reset again afterwards."""


class _SceneOwner:
    """Keeps one :class:`~wag_gym.sim.scene.GraspScene` per task, rebuilt when the task changes."""

    def __init__(self) -> None:
        self._scene = None

    def _scene_for(self, task: TaskParams, joint_damping=(0.0, 0.0, 0.0, 0.0)):
        damping = tuple(float(v) for v in joint_damping)
        if self._scene is not None and (
            self._scene.task != task or self._scene.joint_damping != damping
        ):
            self.close()
        if self._scene is None:
            from wag_gym.sim.scene import GraspScene  # PyBullet only when a scene is needed

            self._scene = GraspScene(task, joint_damping=damping)
        return self._scene

    def close(self) -> None:
        if self._scene is not None:
            self._scene.close()
            self._scene = None

    def __getstate__(self) -> dict:
        """Everything but the PyBullet client (rebuilt on demand)."""
        return {**self.__dict__, "_scene": None}


class ModelPhysics(_SceneOwner):
    """The analytic model as the world: the outcome of a segment is its plan."""

    name = "model"

    def __init__(self) -> None:
        super().__init__()
        self._task: TaskParams | None = None

    def reset(
        self,
        task: TaskParams,
        theta: np.ndarray,
        mode: ContactMode,
        plant: PlantDraw | None = None,
    ) -> None:
        self._task = task  # the model is the world: a plant draw changes nothing

    def run(self, plan: PlanResult) -> SegmentOutcome:
        return SegmentOutcome(
            q=plan.q[-1].copy(),
            theta=plan.theta[-1].copy(),
            theta_dot=plan.theta_dot[-1].copy(),
            cost=float(plan.cost),
        )

    def scene_at(self, q: np.ndarray, theta: np.ndarray):
        scene = self._scene_for(self._task)
        scene.reset(q, theta)
        return scene


class PyBulletPhysics(_SceneOwner):
    """PyBullet as the world: planned torques as feedforward plus PD tracking.

    Args:
        settings: The executor's gains and tolerances
            (:class:`~wag_gym.sim.executor.ExecutionSettings`; None for the defaults).
        solver_settings: Settings of the inverse problem that gives the holding torques at reset.
        hold_time: Length [s] of the static segment whose first torques hold the grasp at reset.
    """

    name = "pybullet"

    def __init__(
        self, settings=None, solver_settings: SolverSettings | None = None, hold_time: float = 0.1
    ) -> None:
        super().__init__()
        self.settings = settings
        self.solver_settings = solver_settings or SolverSettings()
        self.hold_time = float(hold_time)
        self._noise = None
        self._feedback_state = None  # the contact feedback's integrators, across segments

    def reset(
        self,
        task: TaskParams,
        theta: np.ndarray,
        mode: ContactMode,
        plant: PlantDraw | None = None,
    ) -> None:
        from wag_gym.sim.executor import ContactFeedbackState, TorqueNoise

        if plant is None:
            scene = self._scene_for(task)
            self._noise = None
        else:  # the plant differs from the model; only the scene and the actuators know it
            scene = self._scene_for(plant.plant_task(task), plant.joint_damping)
            self._noise = TorqueNoise(
                plant.torque_noise_relative,
                plant.torque_noise_absolute,
                np.random.default_rng(plant.noise_seed),
            )
        scene.reset(task.q_start, theta)
        self._feedback_state = ContactFeedbackState()
        # hold the grasp: the model's static torques of the initial state (the plan's first
        # instant)
        hold = solve_segment(
            task, mode, 0.0, min(self.hold_time, task.t_goal), theta, settings=self.solver_settings
        )
        scene.apply_torques(hold.tau[0])

    def run(self, plan: PlanResult) -> SegmentOutcome:
        from wag_gym.sim.executor import execute_plan

        if self._scene is None:
            raise RuntimeError("PyBulletPhysics.run() before reset()")
        ex = execute_plan(self._scene, plan, self.settings, self._noise, self._feedback_state)
        failure, code = "", FailureCode.NONE
        touching = ex.touching[-1] if len(ex.touching) else np.zeros(4, dtype=bool)
        contacts = tuple(int(k) for k in np.flatnonzero(touching))
        dt = self._scene.task.dt
        q_ddot = (ex.q_dot[-1] - ex.q_dot[-2]) / dt if len(ex.t) > 1 else np.zeros(3)
        if ex.failure:
            failure = f"PyBullet: {ex.failure} at t={ex.failure_time:.3f}"
            code = FailureCode.PYBULLET_EXECUTION
        return SegmentOutcome(
            q=ex.q[-1].copy(),
            theta=ex.theta[-1].copy(),
            theta_dot=ex.theta_dot[-1].copy(),
            cost=float(ex.cost),
            failure=failure,
            code=code,
            execution=ex,
            info={
                "new_contacts_measured": tuple(int(k) for k, _ in ex.new_contacts),
                "pose_error_mm": 1e3 * ex.final_position_error,
                "pose_error_deg": math.degrees(ex.final_angle_error),
                "max_pose_error_mm": 1e3 * float(ex.position_error.max()),
                "contacts_measured": contacts,
            },
            measured=MeasuredState(
                q=ex.q[-1].copy(),
                q_dot=ex.q_dot[-1].copy(),
                q_ddot=q_ddot,
                theta=ex.theta[-1].copy(),
                theta_dot=ex.theta_dot[-1].copy(),
                contacts=contacts,
            ),
        )

    def scene_at(self, q: np.ndarray, theta: np.ndarray):
        if self._scene is None:
            raise RuntimeError("PyBulletPhysics.scene_at() before reset()")
        return self._scene


def make_physics(
    name: str,
    execution_settings=None,
    solver_settings: SolverSettings | None = None,
    hold_time: float = 0.1,
) -> Physics:
    """The backend named ``name`` (``"pybullet"`` or ``"model"``).

    Args:
        name: ``"pybullet"`` or ``"model"``.
        execution_settings: PyBullet's executor settings: None (the defaults), an
            :class:`~wag_gym.sim.executor.ExecutionSettings` or a mapping of its fields
            (checked with either physics, used by PyBullet's).
        solver_settings: The inverse problem's settings (the holding torques at reset).
        hold_time: Length [s] of the static segment that holds the grasp at reset.

    Raises:
        ValueError: for another name or bad execution settings.
    """
    if execution_settings is not None:
        from wag_gym.sim.executor import ExecutionSettings

        execution_settings = ExecutionSettings.of(execution_settings)
    if name == "model":
        return ModelPhysics()
    if name == "pybullet":
        return PyBulletPhysics(execution_settings, solver_settings, hold_time)
    raise ValueError(f"physics must be 'pybullet' or 'model', got {name!r}")
