"""WholeArmGrasp-v0: the paper's hybrid plan as a Gymnasium environment."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from wag_gym.grasp import Grasp, initial_grasp
from wag_gym.mechanics.feasibility import check_feasibility, check_feasibility_batch
from wag_gym.mechanics.instant import counting_condition
from wag_gym.mechanics.inverse import PlanResult, SolverSettings, solve_segment
from wag_gym.modes import ContactMode
from wag_gym.task import DEFAULT_TASK, TaskParams

__all__ = ["WholeArmGraspEnv", "N_MODES", "decode_mode", "mode_index"]

N_MODES = 16  # bit k of the mode index: link k slides (if it is in contact), else it rolls
OBS_SIZE = 37
_COLORS = {"-": (0.55, 0.55, 0.55, 1.0), "R": (0.15, 0.35, 0.85, 1.0), "S": (0.95, 0.5, 0.1, 1.0)}


def decode_mode(index: int, contacts: tuple[int, ...]) -> ContactMode:
    """The contact mode of action index ``index`` for the links in contact.

    Bit ``k`` of ``index`` set means link ``k`` slides, clear means it rolls; links not in
    contact are ``-`` whatever their bit. Several indices therefore name the same mode; the
    *canonical* one has the bits of links not in contact clear (see ``action_masks``).
    """
    chars = ["-"] * 4
    for k in contacts:
        chars[k] = "S" if (int(index) >> k) & 1 else "R"
    return ContactMode("".join(chars))


def mode_index(mode: ContactMode | str) -> int:
    """The canonical action index of a mode (bit k set where link k slides)."""
    mode = ContactMode.parse(mode)
    return sum(1 << k for k, c in enumerate(mode.text) if c == "S")


def _canonical(index: int, contacts: tuple[int, ...]) -> bool:
    return all(not (int(index) >> k) & 1 for k in range(4) if k not in contacts)


@functools.cache
def _candidates(contacts: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The canonical indices of the contacts present, those that pass (22)-(23), their codes.

    Returns:
        ``(canonical, counted, codes)``: index arrays and the mode codes of ``counted``, shape
        (len(counted), 4). Shared between calls: not to be modified.
    """
    canonical = [i for i in range(N_MODES) if _canonical(i, contacts)]
    counted = [i for i in canonical if counting_condition(decode_mode(i, contacts).codes) == 0]
    codes = np.array([decode_mode(i, contacts).codes for i in counted], dtype=np.int64)
    return np.array(canonical), np.array(counted, dtype=np.int64), codes.reshape(-1, 4)


@dataclass
class _Segment:
    plan: PlanResult
    execution: object | None  # ExecutionResult in PyBullet, None with the model only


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
    ("contacts never break").

    ## Action Space
    ``Tuple((Discrete(16), Box(0, 1, (1,), float32)))``:

    * the mode index ``m``: bit ``k`` set means link ``k`` (0 f1l1, 1 f1l2, 2 f2l1, 3 f2l2)
      slides, clear means it rolls; it applies to the links in contact, others are ``-``;
    * the switching fraction ``u``: the next switching time is
      ``t_next = t + min_segment + u (t_goal - t - min_segment)``; when fewer than
      ``min_segment`` seconds would remain after it, or at the ``max_decisions``-th decision,
      the segment runs to ``t_goal`` (final-segment rule).

    :meth:`action_masks` gives the mode indices that satisfy (22)-(28) at the current state with
    the contacts present (canonical indices only) and, with ``mask_forces=True`` (default), whose
    contact-force problem (eq. 32) is feasible there. This goes beyond the paper's conditions on
    purpose: on the default task (22)-(28) hold for every mode that passes the counting at every
    switching state, while the force problem at rest rules out, e.g., ``-R-S`` before about
    1 s; ``mask_forces=False`` gives the paper's conditions alone. The same check decides
    whether the chosen mode is feasible at ``t_j``. The SB3-ready encodings are wrappers:
    :mod:`wag_gym.envs.wrappers`.

    ## Observation Space
    ``Box(float32, shape (37,))`` with finite bounds; values are clipped to them:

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
    ``WholeArmGraspRandom-v0``) each reset draws a task of :mod:`wag_gym.envs.tasks` from
    ``np_random``; ``reset(options={"task_family": "random"})`` or ``options={"task_seed": n}``
    (task ``n`` of the family) or ``options={"task": TaskParams(...)}`` select per episode.

    ## Episode End
    *Termination*: the segment reached ``t_goal`` (success when the object is within
    ``goal_tolerance`` = (5 mm, 1 deg) of the goal pose: ``info["is_success"]``), or a failure:
    the chosen mode violates (22)-(28) at ``t_j`` or along the segment (or the inverse problem
    fails: QP infeasible, contact past a link end, ...), a planned torque exceeds
    ``torque_limit``, PyBullet loses a contact of the mode, or the object drifts from the plan by
    more than the executor's tolerance (10 mm, 5 deg). *Truncation* never happens: the decision
    cap forces the last segment to ``t_goal``, so every episode terminates within
    ``max_decisions`` steps.

    ## Arguments
    ``gym.make("WholeArmGrasp-v0", physics="pybullet", task=None, task_family="default",
    task_pool=None, min_segment=0.1, max_decisions=10, torque_limit=30.0, reward_scale=0.01,
    failure_penalty=None, goal_tolerance=(0.005, math.radians(1)), mask_forces=True,
    solver_settings=None, execution_settings=None, render_mode=None, render_size=(480, 360))``

    * ``physics``: ``"pybullet"`` (default) or ``"model"`` (the inverse problem only, fast).
    * ``task``: a :class:`~wag_gym.task.TaskParams` (default the paper's).
    * ``task_family``: ``"default"`` or ``"random"``; ``task_pool``: draw random tasks from the
      family's first ``task_pool`` seeded tasks (cached grasps: fast resets) instead of fresh
      draws.
    * ``render_mode``: ``None``, ``"rgb_array"`` (headless TinyRenderer, uint8 HxWx3) or
      ``"human"`` (the same frame shown with matplotlib). Rolling links are drawn blue, sliding
      links orange, free links grey (the paper's fig. 11 draws them thick and thin). One frame
      per decision; decisions are at least ``min_segment`` = 0.1 s of simulated time apart, so
      ``metadata["render_fps"] = 10`` never plays faster than the physics.

    ## Version History
    * v0: initial version.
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
    ):
        if physics not in ("pybullet", "model"):
            raise ValueError(f"physics must be 'pybullet' or 'model', got {physics!r}")
        if task_family not in ("default", "random"):
            raise ValueError(f"task_family must be 'default' or 'random', got {task_family!r}")
        if task is not None and not isinstance(task, TaskParams):
            raise ValueError(f"task must be a TaskParams, got {type(task).__name__}")
        if task_pool is not None and (not isinstance(task_pool, int) or task_pool < 1):
            raise ValueError(f"task_pool must be a positive integer or None, got {task_pool!r}")
        if not (isinstance(max_decisions, int) and max_decisions >= 1):
            raise ValueError(f"max_decisions must be a positive integer, got {max_decisions!r}")
        base = task or DEFAULT_TASK
        if not 0.0 < min_segment < base.t_goal:
            raise ValueError(
                f"min_segment must lie in (0, t_goal={base.t_goal}), got {min_segment!r}"
            )
        if not torque_limit > 0:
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
        self.reward_scale = float(reward_scale)
        self._penalty_override = failure_penalty
        self.goal_tolerance = (float(goal_tolerance[0]), float(goal_tolerance[1]))
        self.mask_forces = bool(mask_forces)
        self.solver_settings = solver_settings or SolverSettings()
        self.execution_settings = execution_settings
        self.render_mode = render_mode
        self.render_size = render_size

        self.action_space = spaces.Tuple(
            (spaces.Discrete(N_MODES), spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32))
        )
        low, high = self._obs_bounds()
        self.observation_space = spaces.Box(low, high, dtype=np.float32)

        self._scene = None
        self._base_task = base
        self._set_task(base, initial_grasp(base))
        self._reset_state()

    # ------------------------------------------------------------------ set-up helpers
    @staticmethod
    def _obs_bounds() -> tuple[np.ndarray, np.ndarray]:
        hi = np.ones(OBS_SIZE, dtype=np.float32)
        lo = np.zeros(OBS_SIZE, dtype=np.float32)
        lo[2:8] = -1.0
        hi[4] = lo[4] = np.pi
        lo[4] = -np.pi
        hi[7], lo[7] = np.pi, -np.pi
        hi[8:12], lo[8:12] = np.pi, -np.pi
        hi[12:16], lo[12:16] = 20.0, -20.0
        return lo, hi

    @property
    def failure_penalty(self) -> float:
        """Raw cost added on failure (default: the largest cost of any successful episode)."""
        if self._penalty_override is not None:
            return float(self._penalty_override)
        return 4.0 * self.torque_limit**2 * self.task.t_goal

    def _set_task(self, task: TaskParams, grasp: Grasp) -> None:
        if self._scene is not None and self._scene.task != task:
            self._scene.close()
            self._scene = None
        self.task = task
        self.grasp = grasp

    def _ensure_scene(self):
        if self._scene is None:
            from wag_gym.sim.scene import GraspScene

            self._scene = GraspScene(self.task)
        return self._scene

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
        self.segments: list[_Segment] = []
        self._done = False
        self._last_info = self._info()
        self._frame_colors = None

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode (see the class docstring, *Starting State*).

        Args:
            seed: Seeds ``np_random`` (used by the randomized family only).
            options: ``{"task_family": "default" | "random"}``, ``{"task_seed": int}`` or
                ``{"task": TaskParams}``.

        Returns:
            ``(observation, info)``.
        """
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"task_family", "task_seed", "task"}
        if unknown:
            raise ValueError(
                f"unknown reset options {sorted(unknown)}; expected task_family, task_seed or task"
            )
        family = options.get("task_family", self.task_family)
        if family not in ("default", "random"):
            raise ValueError(f"task_family must be 'default' or 'random', got {family!r}")
        from wag_gym.envs.tasks import sample_task, seeded_task

        if "task" in options:
            task = options["task"]
            if not isinstance(task, TaskParams):
                raise ValueError(f"options['task'] must be a TaskParams, got {type(task).__name__}")
            self._set_task(task, initial_grasp(task))
        elif "task_seed" in options:
            n = options["task_seed"]
            if not isinstance(n, (int, np.integer)) or n < 0:
                raise ValueError(f"options['task_seed'] must be an integer >= 0, got {n!r}")
            self._set_task(*seeded_task(int(n)))
        elif family == "random":
            if self.task_pool:
                self._set_task(*seeded_task(int(self.np_random.integers(self.task_pool))))
            else:
                self._set_task(*sample_task(self.np_random))
        else:
            self._set_task(self._base_task, initial_grasp(self._base_task))
        self._reset_state()
        if self.physics == "pybullet":
            self._ensure_scene().reset(self.task.q_start, self.theta)
            # hold the grasp: the static torques of the initial state (the plan's first instant)
            hold = solve_segment(
                self.task,
                self.mode,
                0.0,
                min(self.min_segment, self.task.t_goal),
                self.theta,
                settings=self.solver_settings,
            )
            self._scene.apply_torques(hold.tau[0])
        self._update_contact_positions()
        self._last_info = self._info()
        if self.render_mode == "human":
            self.render()
        return self._observation(), dict(self._last_info)

    def step(self, action):
        """Plan and execute one segment; see the class docstring.

        Raises:
            RuntimeError: when called after the episode terminated.
            ValueError: when the action is not in the action space.
        """
        if self._done:
            raise RuntimeError("step() called after the episode terminated; call reset() first")
        index, frac = self.decode(action)
        mode = decode_mode(index, self.mode.contacts)
        t_next = self._next_time(frac)
        info = self._info(mode=str(mode), switch_time=t_next)
        cost = 0.0
        failure = ""
        code = 0
        report = self._feasibility(mode)
        seg = None
        if not report.feasible:
            failure, code = (
                f"mode {mode} infeasible at t={self.t:.3f}: {report.condition}",
                report.code,
            )
        else:
            seg = solve_segment(
                self.task,
                mode,
                self.t,
                t_next,
                self.theta,
                self.theta_dot,
                self.solver_settings,
                segment_index=len(self.segments),
            )
            info["planned_cost"] = seg.cost
            info["contact_events"] = tuple(
                f"t={e.time:.3f} link {e.link} joined {e.joined_as} -> {e.mode_after}"
                for e in seg.events
            )
            peak = float(np.abs(seg.tau).max()) if len(seg.tau) else 0.0
            if not seg.feasible:
                f = seg.failure
                where = "" if f.link is None else f" (link {f.link})"
                failure, code = f"{f.condition}{where} at t={f.time:.3f}", f.code
            elif peak > self.torque_limit:
                failure, code = (
                    f"torque {peak:.1f} N m exceeds torque_limit {self.torque_limit}",
                    111,
                )
        if seg is not None and not failure:
            cost = seg.cost
            execution = None
            if self.physics == "pybullet":
                from wag_gym.sim.executor import execute_plan

                execution = execute_plan(self._scene, seg, self.execution_settings)
                cost = execution.cost
                info["new_contacts_measured"] = tuple(int(k) for k, _ in execution.new_contacts)
                info["pose_error_mm"] = 1e3 * execution.final_position_error
                info["pose_error_deg"] = math.degrees(execution.final_angle_error)
                info["max_pose_error_mm"] = 1e3 * float(execution.position_error.max())
                self.q_measured = execution.q[-1].copy()
                self.theta_measured = execution.theta[-1].copy()
                self.theta_dot_measured = execution.theta_dot[-1].copy()
                if execution.failure:
                    failure, code = (
                        f"PyBullet: {execution.failure} at t={execution.failure_time:.3f}",
                        112,
                    )
            else:
                self.q_measured = seg.q[-1].copy()
                self.theta_measured = seg.theta[-1].copy()
                self.theta_dot_measured = seg.theta_dot[-1].copy()
            self.segments.append(_Segment(seg, execution))
            self.t = t_next
            self.theta = seg.theta[-1].copy()
            self.theta_dot = seg.theta_dot[-1].copy()
            self.mode = ContactMode(seg.modes[-1])
            self._update_contact_positions()
        self.decisions += 1
        penalty = self.failure_penalty if failure else 0.0
        self.episode_cost += cost + penalty
        success = False
        if not failure and self.t >= self.task.t_goal:
            err = np.asarray(self.task.q_goal) - self.q_measured
            success = bool(
                np.hypot(err[0], err[1]) <= self.goal_tolerance[0]
                and abs(err[2]) <= self.goal_tolerance[1]
            )
            if not success:
                failure, code = "goal pose missed beyond goal_tolerance", 113
                penalty = self.failure_penalty
                self.episode_cost += penalty
        terminated = bool(failure) or self.t >= self.task.t_goal
        self._done = terminated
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
        self._last_info = info
        reward = -self.reward_scale * (cost + penalty)
        if self.render_mode == "human":
            self.render()
        return self._observation(), float(reward), terminated, False, dict(info)

    def action_masks(self) -> np.ndarray:
        """Mode indices that satisfy (22)-(28) at the current state with the contacts present.

        Only canonical indices (bits of links not in contact clear) are marked, so each mode has
        one valid index. When no mode is feasible (the episode will fail whatever is chosen),
        the canonical modes that pass the counting conditions (22)-(23) are marked instead, so
        that maskable agents always have an action. The candidate modes are checked in one
        compiled call (:func:`~wag_gym.mechanics.feasibility.check_feasibility_batch`), with the
        same verdict as :func:`~wag_gym.check_feasibility` mode by mode.

        Returns:
            Boolean array of shape (16,).
        """
        canon, counted, codes = _candidates(self.mode.contacts)
        mask = np.zeros(N_MODES, dtype=bool)
        if len(counted):
            verdicts, _, _ = check_feasibility_batch(modes=codes, **self._check_args())
            mask[counted] = verdicts == 0
        if not mask.any():
            mask[counted if len(counted) else canon] = True
        return mask

    def render(self):
        """Render the current state (see ``render_mode``); returns the frame for ``rgb_array``."""
        if self.render_mode is None:
            gym.logger.warn("render() called with render_mode=None; pass render_mode to make()")
            return None
        scene = self._ensure_scene()
        if self.physics == "model":
            scene.reset(self.q_measured, self.theta_measured)
        scene.set_link_colors([_COLORS[c] for c in self.mode.text])
        frame = scene.render_rgb(*self.render_size)
        if self.render_mode == "rgb_array":
            return frame
        import matplotlib.pyplot as plt

        if getattr(self, "_fig", None) is None:
            self._fig, ax = plt.subplots()
            self._img = ax.imshow(frame)
            ax.set_axis_off()
        else:
            self._img.set_data(frame)
        self._fig.canvas.draw_idle()
        plt.pause(1.0 / self.metadata["render_fps"])
        return None

    def close(self) -> None:
        if self._scene is not None:
            self._scene.close()
            self._scene = None
        if getattr(self, "_fig", None) is not None:
            import matplotlib.pyplot as plt

            plt.close(self._fig)
            self._fig = None

    # ------------------------------------------------------------------ pickling
    def __getstate__(self) -> dict:
        """Everything but the PyBullet client and any figure (they are rebuilt on demand)."""
        state = self.__dict__.copy()
        state["_scene"] = None
        state["_fig"] = None
        state.pop("_img", None)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        if self.physics == "pybullet" and not self._done and self.segments is not None:
            # the PyBullet world is not pickled: an episode in progress cannot continue
            self._done = True

    # ------------------------------------------------------------------ export
    def export_trajectory(self, path) -> None:
        """Write the episode's planned and executed trajectories to CSV.

        Columns: those of the mechanics core's ``trajectory.csv`` (:mod:`wag_gym.plan`), then the
        executed object pose ``x_exec, z_exec, phi_exec`` and the measured contact states
        ``touch1..4`` and ``slide1..4`` (PyBullet; the last sample held). With
        ``physics="model"`` the executed columns repeat the plan.
        """
        from wag_gym.mechanics.inverse import concatenate_results
        from wag_gym.plan import write_trajectory_csv

        if not self.segments:
            raise ValueError("no segment has been executed in this episode yet")
        plan = concatenate_results([s.plan for s in self.segments])
        extra = {
            k: []
            for k in (
                "x_exec",
                "z_exec",
                "phi_exec",
                *(f"touch{i}" for i in range(1, 5)),
                *(f"slide{i}" for i in range(1, 5)),
            )
        }
        for seg in self.segments:
            ex = seg.execution
            n = len(seg.plan.t)
            if ex is None:
                q = seg.plan.q
                touch = np.array([[c != "-" for c in m] for m in seg.plan.modes])
                slide = np.array([[c == "S" for c in m] for m in seg.plan.modes])
            else:
                rows = np.searchsorted(ex.t, seg.plan.t, side="right") - 1
                q = ex.q[np.clip(rows, 0, len(ex.t) - 1)]
                samples = np.searchsorted(ex.sample_index, np.arange(n), side="right") - 1
                samples = np.clip(samples, 0, max(len(ex.sample_index) - 1, 0))
                touch = ex.touching[samples] if len(ex.touching) else np.zeros((n, 4), bool)
                slide = ex.sliding[samples] if len(ex.sliding) else np.zeros((n, 4), bool)
            for name, col in zip(("x_exec", "z_exec", "phi_exec"), q.T):
                extra[name].extend(f"{v:.10g}" for v in col)
            for i in range(4):
                extra[f"touch{i + 1}"].extend(int(v) for v in touch[:, i])
                extra[f"slide{i + 1}"].extend(int(v) for v in slide[:, i])
        write_trajectory_csv(plan, path, extra)

    # ------------------------------------------------------------------ internals
    @property
    def q_nominal(self) -> np.ndarray:
        """The object's pose on the nominal trajectory at the current switching time (eq. 29)."""
        from wag_gym.trajectory import nominal_pose

        return nominal_pose(self.task.q_start, self.task.q_goal, self.task.t_goal, self.t)

    def decode(self, action) -> tuple[int, float]:
        """``(mode index, switching fraction)`` of an action; ValueError for an invalid one.

        The action-encoding subclasses (:mod:`wag_gym.envs.wrappers`) override this.
        """
        try:
            ok = self.action_space.contains(action)
        except Exception:  # noqa: BLE001 - malformed actions must give the error below
            ok = False
        if not ok:
            raise ValueError(
                f"invalid action {action!r}: expected an element of {self.action_space} "
                f"(mode index in 0..{N_MODES - 1}, switching fraction array of shape (1,) in "
                f"[0, 1], float32)"
            )
        return int(action[0]), float(np.asarray(action[1]).reshape(-1)[0])

    def fraction_for(self, t_next: float) -> float:
        """The switching fraction ``u`` that gives the next switching time ``t_next``.

        Inverse of the rule in the class docstring; ``t_next >= t_goal`` gives 1. The final-segment
        rule may still move a time within ``min_segment`` of ``t_goal`` to ``t_goal``.

        Raises:
            ValueError: if ``t_next`` is not after ``t + min_segment`` (up to 1 us).
        """
        t, T, dmin = self.t, self.task.t_goal, self.min_segment
        if not math.isfinite(t_next) or t_next < t + dmin - 1e-6:
            raise ValueError(f"t_next={t_next} must be >= t + min_segment = {t + dmin:.6f}")
        span = T - t - dmin
        return 1.0 if span <= 0 or t_next >= T else min(max((t_next - t - dmin) / span, 0.0), 1.0)

    def _check_args(self) -> dict:
        """Arguments of the feasibility checks at the current switching time (object at rest)."""
        return {
            "task": self.task,
            "q": self.q_nominal,
            "theta": self.theta,
            "theta_dot": self.theta_dot,
            "settings": self.solver_settings,
            "forces": self.mask_forces,
        }

    def _feasibility(self, mode: ContactMode):
        return check_feasibility(mode=mode, **self._check_args())

    def _next_time(self, frac: float) -> float:
        t, T, dmin = self.t, self.task.t_goal, self.min_segment
        t_next = t + dmin + frac * max(T - t - dmin, 0.0)
        if T - t_next < dmin or self.decisions + 1 >= self.max_decisions:
            t_next = T
        return float(min(t_next, T))

    def _update_contact_positions(self) -> None:
        from wag_gym.mechanics.feasibility import mode_matrices

        mm = mode_matrices(
            self.task, self.q_nominal, self.theta, self.mode, settings=self.solver_settings
        )
        self.contact_positions = np.array(
            [
                mm.contact_positions[k] / self.task.link_length if self.mode.text[k] != "-" else 0.0
                for k in range(4)
            ]
        )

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
                [c != "-" for c in self.mode.text],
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
            "is_success": False,
        }
        info.update(overrides)
        return info
