"""A PyBullet scene that mirrors the analytic planar whole-arm grasp model.

Everything is built from one :class:`~wag_gym.task.TaskParams`; the scene holds no second copy of
any number of the model. Conventions are those of :mod:`wag_gym.task`:

* **Frames.** The hand frame's ``(x, z)`` is PyBullet's ``(x, 0, z)``; the model's plane is the
  world x-z plane, ``y`` is the extrusion direction. A model angle turns ``+x`` toward ``+z``,
  which in PyBullet's right-handed frame is a rotation about **-y**, so every revolute joint axis
  is ``(0, -1, 0)`` and a PyBullet joint angle *is* the model's angle (no sign flips anywhere).
  Gravity is ``(g_x, 0, g_z)`` from ``task.gravity``.
* **Hand.** One fixed-base multibody. The base is the palm (mass 0, visual only: the model has
  no palm contact). Links 0..3 are the model's links (f1l1, f1l2, f2l1, f2l2), so PyBullet link
  and joint indices equal the model's link and joint indices. Each link frame sits on its
  proximal joint with ``+x`` along the link; the centre of mass is at ``(link_com, 0, 0)``, the
  inertia about it is ``link_inertia`` about y (the in-plane axis) and z, ``m r^2 / 2`` about the
  link axis (irrelevant in the plane). Links are capsules (``GEOM_CAPSULE``, radius
  ``link_radius``, cylinder length ``link_length``, rotated from the capsule's z axis onto x).
* **Object.** A second fixed-base multibody whose generalized coordinates *are* the model's
  ``q = (x, z, phi)``: massless base at the origin, massless link 0 on a prismatic joint along x,
  massless link 1 on a prismatic joint along z, link 2 (the ellipse: ``object_mass``,
  in-plane inertia ``object_inertia`` about y at its centre) on a revolute joint about -y, plus a
  massless visual-only link 3 welded to it (an orientation marker along the body x axis). This is
  the planar constraint; the object's mass matrix is exactly ``diag(m, m, I)``. Its collision
  shape is the convex hull of an elliptic prism of depth :data:`OBJECT_DEPTH` (see *Mesh*).
* **Materials.** Bullet combines two bodies' coefficients by multiplying them, so the object's
  lateral friction is 1 and finger link ``k``'s is ``task.link_friction[k]`` (``task.mu`` unless
  the task has per-link ``link_mu``; the palm, which has no collision shape, ``task.mu``): every
  finger-object pair has friction exactly its link's ``mu`` (docs/modeling.md §4). Rolling
  and spinning friction and restitution are 0 everywhere, as are
  the multibodies' linear/angular damping (Bullet's default is 0.04) and, unless the scene is
  given ``joint_damping`` (a mismatched plant, :mod:`wag_gym.envs.mismatch`), the joints'; sleeping
  is disabled. The default velocity motors of all 7 joints are switched off (force 0); the
  fingers are torque controlled. Only finger-object contacts exist: the palm and the object's
  helper links have no collision shape and every hand-hand pair (self collision) is filtered out.
* **Mesh.** Bullet inflates convex hulls by a collision margin (:data:`HULL_MARGIN`, 1 mm; the
  build checks it). The hull vertices therefore lie on the ellipse's *inner* parallel curve at
  distance ``HULL_MARGIN`` (``E(psi) - margin * n(psi)``, ``n`` the outward normal) at equally
  spaced parameter angles ``psi``, so that hull + margin approximates the ellipse from inside.
  For an inscribed polygon with ``n`` such vertices the outline error is at most about
  ``max(a, b) (1 - cos(pi / n))``; :func:`ellipse_vertex_count` picks the smallest ``n`` with
  bound <= :data:`MESH_TOLERANCE` (0.1 mm; 96 vertices per face for the default ellipse).
  Bullet's hull computer moves the vertices inward by up to about 0.04 mm more; measured with
  sphere probes, the collision outline lies 0 to 0.12 mm inside the true ellipse.
* **Solver.** ``fixedTimeStep = task.dt`` (at most 1 ms, else ``ValueError``), ``numSubSteps =
  0`` (one solver pass per ``stepSimulation``), ``numSolverIterations = 150``,
  ``deterministicOverlappingPairs = 1``, ``enableConeFriction = 0``. The pyramid friction model
  has one friction direction in the plane and one along y, so in the plane it is exactly the
  model's ``|f_T| <= mu f_N``. Other parameters keep Bullet's defaults (contact ERP, breaking
  threshold 2 cm, no split impulse for multibodies).
* **Reset.** :meth:`GraspScene.reset` calls ``resetSimulation`` and rebuilds both bodies (about 3
  ms), then sets every joint with ``resetJointState``. Resetting only the joints would
  keep Bullet's persistent contact manifolds and their warm-start impulses from the previous run;
  the rebuild makes a run depend on nothing but the calls since the last reset, so the same calls
  give bit-identical states in any scene.
* **Torques** are a zero-order hold: :meth:`GraspScene.apply_torques` stores them and
  :meth:`GraspScene.step` applies them (``TORQUE_CONTROL``) before every ``stepSimulation``
  (Bullet clears applied joint torques after each step).
* **Camera.** :meth:`GraspScene.render_rgb` uses ``ER_TINY_RENDERER`` (headless) with the camera
  on the +y side looking along -y, up vector ``-z``: hand x points right and hand z points down
  in the image, so the palm is at the top and the fingers reach down around the object.
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
import sys
from dataclasses import dataclass

import numpy as np
import pybullet
from pybullet_utils import bullet_client

from wag_gym.task import TaskParams

__all__ = [
    "GraspScene",
    "ContactRecord",
    "ellipse_vertex_count",
    "outline_error_bound",
    "hull_vertices_2d",
    "object_mesh",
    "OBJECT_DEPTH",
    "HULL_MARGIN",
    "MESH_TOLERANCE",
    "MAX_DT",
    "NUM_SOLVER_ITERATIONS",
    "MESH_CACHE_SIZE",
]

OBJECT_DEPTH = 0.05
"""Extrusion depth of the object along y [m] (geometry of the simulation only)."""
HULL_MARGIN = 1e-3
"""Bullet's collision margin of a ``GEOM_MESH`` convex hull [m] (checked when building)."""
MESH_TOLERANCE = 1e-4
"""Design bound on the object's collision outline error [m]."""
MAX_DT = 1e-3
"""Largest allowed physics step [s] (1 kHz)."""
NUM_SOLVER_ITERATIONS = 150
"""Fixed number of constraint-solver iterations per step."""
MESH_CACHE_SIZE = 512
"""Object geometries whose PyBullet mesh arguments :func:`object_mesh` keeps (about 54 KB each)."""

_Y_TO_X = (0.0, math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4))  # turns local z onto x
_AXIS = (0.0, -1.0, 0.0)  # +x toward +z
_IDENTITY = (0.0, 0.0, 0.0, 1.0)
_PALM_RGBA = (0.35, 0.35, 0.4, 1.0)
_LINK_RGBA = (0.85, 0.55, 0.2, 1.0)
_OBJECT_RGBA = (0.3, 0.6, 0.85, 1.0)
_MARKER_RGBA = (0.1, 0.1, 0.1, 1.0)


def outline_error_bound(a: float, b: float, n: int) -> float:
    """Bound on the outline error of a polygon inscribed in an ellipse.

    Vertices at ``n`` equally spaced parameter angles. The ellipse is the image of the unit
    circle under ``diag(a, b)``; the inscribed regular n-gon deviates from the circle by
    ``1 - cos(pi / n)``, and the map stretches no distance by more than ``max(a, b)``.

    Args:
        a: Semi-axis along body x [m].
        b: Semi-axis along body z [m].
        n: Number of vertices.

    Returns:
        ``max(a, b) * (1 - cos(pi / n))`` [m].
    """
    return max(a, b) * (1.0 - math.cos(math.pi / n))


def ellipse_vertex_count(a: float, b: float, tol: float = MESH_TOLERANCE) -> int:
    """Smallest vertex count whose :func:`outline_error_bound` is at most ``tol``.

    Args:
        a: Semi-axis along body x [m].
        b: Semi-axis along body z [m].
        tol: Allowed outline error [m].

    Returns:
        The vertex count (at least 8).
    """
    if not tol > 0.0:
        raise ValueError(f"tol must be > 0, got {tol!r}")
    n = max(8, math.ceil(math.pi / math.acos(1.0 - tol / max(a, b))))
    while outline_error_bound(a, b, n) > tol:  # guard against rounding in acos
        n += 1
    return n


def hull_vertices_2d(a: float, b: float, n: int, margin: float = HULL_MARGIN) -> np.ndarray:
    """Body-frame outline vertices of the object's collision hull, shape (n, 2) as (x, z).

    Points ``E(psi) - margin n(psi)`` of the ellipse's inner parallel curve at parameter angles
    ``psi = 2 pi i / n`` (``E = (a cos psi, b sin psi)``, ``n`` the unit outward normal), so that
    the hull inflated by Bullet's margin approximates the ellipse.

    Args:
        a: Semi-axis along body x [m].
        b: Semi-axis along body z [m].
        n: Number of vertices.
        margin: Collision margin to compensate [m].

    Returns:
        The vertices, counter-clockwise in the x-z plane.
    """
    if margin >= min(a, b) ** 2 / max(a, b):
        raise ValueError(f"margin {margin} exceeds the ellipse's smallest radius of curvature")
    psi = 2.0 * np.pi * np.arange(n) / n
    c, s = np.cos(psi), np.sin(psi)
    nx, nz = b * c, a * s
    norm = np.hypot(nx, nz)
    return np.stack([a * c - margin * nx / norm, b * s - margin * nz / norm], axis=1)


@functools.lru_cache(maxsize=MESH_CACHE_SIZE)
def object_mesh(a: float, b: float, n: int) -> tuple[tuple, tuple, tuple]:
    """The object's mesh arguments for PyBullet, built once per geometry and cached.

    PyBullet 3.2.x leaks references to the ``vertices`` and ``indices`` sequences (and to each
    vertex) passed to ``createCollisionShape`` / ``createVisualShape``: it never frees them, so
    fresh lists on every build grew the process by about 54 KB per reset. Passing the same
    cached tuples makes the leaked references point at objects that live on anyway, so a
    rebuild of an already seen geometry allocates nothing. Each new geometry still costs its
    mesh once (about 54 KB; the cache keeps the :data:`MESH_CACHE_SIZE` most recent).

    Args:
        a: Semi-axis along body x [m].
        b: Semi-axis along body z [m].
        n: Number of outline vertices (:func:`ellipse_vertex_count`).

    Returns:
        ``(hull, visual_vertices, visual_indices)``: the collision hull's ``2 n`` vertices (the
        :func:`hull_vertices_2d` outline at ``y = -+OBJECT_DEPTH / 2``), the visual prism's
        ``2 n + 2`` vertices on the true ellipse (the two cap centres last) and its triangle
        indices (fans on the caps, quads on the side), all as tuples of floats / ints.
    """
    h = 0.5 * OBJECT_DEPTH
    hull = tuple((float(x), y, float(z)) for y in (-h, h) for x, z in hull_vertices_2d(a, b, n))
    psi = 2.0 * np.pi * np.arange(n) / n
    ring = [(float(a * np.cos(s)), float(b * np.sin(s))) for s in psi]
    vv = tuple((x, y, z) for y in (-h, h) for x, z in ring) + ((0.0, -h, 0.0), (0.0, h, 0.0))
    idx = []
    for i in range(n):
        j = (i + 1) % n
        idx += [2 * n, j, i, 2 * n + 1, n + i, n + j]  # caps
        idx += [i, j, n + j, i, n + j, n + i]  # side
    return hull, vv, tuple(idx)


@dataclass(frozen=True)
class ContactRecord:
    """One Bullet contact point between a finger link and the object, in the model's terms.

    Attributes:
        link: Model link index 0..3 (f1l1, f1l2, f2l1, f2l2).
        point: Contact point on the object's surface, hand frame ``(x, z)`` [m].
        point_on_link: Contact point on the link's surface, hand frame ``(x, z)`` [m].
        normal: The model's inward normal ``N`` (pointing into the object), hand frame.
        tangent: The model's tangent ``T = perp(N)`` (``N`` turned by +90 deg).
        distance: Bullet's signed contact distance (negative: penetration) [m].
        normal_force: ``f_N >= 0``, force on the object along ``N`` [N].
        friction_force: ``f_T``, in-plane friction force on the object along ``T`` [N].
        lateral_friction: Bullet's raw friction forces ``(f1, f2)`` on the link [N].
        lateral_friction_dirs: Their world directions, shape (2, 3).
        tangential_velocity: ``v_T = T . (v_object - v_link)`` at the contact (the model's
            relative velocity, eq. 15) [m/s]; ``|v_T|`` small means rolling, else sliding.
        normal_velocity: ``v_N = N . (v_object - v_link)`` [m/s].
    """

    link: int
    point: np.ndarray
    point_on_link: np.ndarray
    normal: np.ndarray
    tangent: np.ndarray
    distance: float
    normal_force: float
    friction_force: float
    lateral_friction: tuple[float, float]
    lateral_friction_dirs: np.ndarray
    tangential_velocity: float
    normal_velocity: float


@contextlib.contextmanager
def _quiet_stdout():
    """Silence the process's C-level stdout (PyBullet's banner would corrupt JSON output)."""
    sys.stdout.flush()
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # no real file descriptor (e.g. captured)
        yield
        return
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), fd)
            yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)


def _point_velocity(state, point) -> np.ndarray:
    """World velocity of the material point ``point`` of a link (``getLinkState`` tuple)."""
    com = np.asarray(state[0])
    v = np.asarray(state[6])
    w = np.asarray(state[7])
    return v + np.cross(w, np.asarray(point) - com)


class GraspScene:
    """The planar two-finger whole-arm grasp in PyBullet (conventions: module docstring).

    Args:
        task: Task parameters; the only source of numbers.
        render: Connect with ``pybullet.GUI`` instead of ``pybullet.DIRECT``.
        joint_damping: Viscous damping of the four finger joints [N m s/rad], Bullet's
            ``jointDamping`` (default 0: the model has none).

    Raises:
        ValueError: if ``task.dt`` exceeds :data:`MAX_DT`, ``task.link_radius`` is 0, the
            ellipse is so elongated that its smallest radius of curvature is below
            :data:`HULL_MARGIN`, or ``joint_damping`` is not four finite numbers >= 0.
    """

    N_JOINTS = 4
    OBJECT_LINK = 2  # PyBullet link index of the ellipse in the object multibody

    def __init__(self, task: TaskParams, render: bool = False, joint_damping=None):
        self._bc = None
        damping = np.zeros(4)
        if joint_damping is not None:
            damping = self._vec("joint_damping", joint_damping, 4)
        if np.any(damping < 0.0):
            raise ValueError(f"joint_damping must be >= 0 [N m s/rad], got {joint_damping!r}")
        self.joint_damping = tuple(float(v) for v in damping)
        if task.dt > MAX_DT:
            raise ValueError(
                f"task.dt = {task.dt} s is longer than the scene's {MAX_DT} s physics step "
                f"(1 kHz); use a smaller dt"
            )
        if task.link_radius <= 0.0:
            raise ValueError("the PyBullet scene needs task.link_radius > 0 (capsule links)")
        a, b = task.semi_axes
        if HULL_MARGIN >= min(a, b) ** 2 / max(a, b):
            raise ValueError(
                f"task.semi_axes = {task.semi_axes!r} is too elongated for the PyBullet scene: "
                f"its smallest radius of curvature min(a, b)^2 / max(a, b) must exceed the "
                f"hull margin {HULL_MARGIN} m"
            )
        self.task = task
        self.render = bool(render)
        self.mesh_vertex_count = ellipse_vertex_count(a, b)
        self._colors = [_LINK_RGBA] * 4
        self._tau = np.zeros(4)
        mode = pybullet.GUI if self.render else pybullet.DIRECT
        with _quiet_stdout():  # the C library prints "argv[0]=" on connect
            self._bc = bullet_client.BulletClient(connection_mode=mode)
        self._client_id = self._bc._client
        self.reset(task.q_start, np.zeros(4))

    # ------------------------------------------------------------------ construction
    @property
    def client_id(self) -> int:
        """The PyBullet physics client id of this scene."""
        return self._client_id

    @property
    def client(self) -> bullet_client.BulletClient:
        """The scene's own PyBullet client (for queries the class does not wrap)."""
        self._check_open()
        return self._bc

    @property
    def connected(self) -> bool:
        """Whether the scene still owns a live PyBullet connection."""
        return self._bc is not None

    def _check_open(self) -> None:
        if self._bc is None:
            raise RuntimeError("GraspScene is closed")

    def _build(self) -> None:
        """Create the world, both multibodies and their materials (after ``resetSimulation``)."""
        t, c = self.task, self._bc
        if self.render:
            c.configureDebugVisualizer(pybullet.COV_ENABLE_RENDERING, 0)
        c.setPhysicsEngineParameter(
            fixedTimeStep=t.dt,
            numSubSteps=0,
            numSolverIterations=NUM_SOLVER_ITERATIONS,
            deterministicOverlappingPairs=1,
            enableConeFriction=0,
        )
        c.setGravity(t.gravity[0], 0.0, t.gravity[1])
        self.hand_id = self._build_hand()
        self.object_id = self._build_object()
        margin = c.getDynamicsInfo(self.object_id, self.OBJECT_LINK)[11]
        if abs(margin - HULL_MARGIN) > 1e-12:
            raise RuntimeError(
                f"this PyBullet build uses a convex-hull margin of {margin} m, the scene assumes "
                f"{HULL_MARGIN} m"
            )
        # materials and joints. NB: changeDynamics silently ignores the other arguments of a
        # link call that also sets linearDamping/angularDamping/activationState (body-level
        # properties), so those go to the base (link -1) in a call of their own.
        for body, n_links in ((self.hand_id, 4), (self.object_id, 4)):
            c.changeDynamics(
                body,
                -1,
                linearDamping=0.0,
                angularDamping=0.0,
                activationState=pybullet.ACTIVATION_STATE_DISABLE_SLEEPING,
            )
            for k in range(-1, n_links):
                # Bullet multiplies the pair's values: the object's 1 times the link's own mu
                mu = 1.0 if body != self.hand_id else t.mu if k < 0 else t.link_friction[k]
                c.changeDynamics(
                    body,
                    k,
                    lateralFriction=mu,
                    rollingFriction=0.0,
                    spinningFriction=0.0,
                    restitution=0.0,
                )
                if k >= 0:
                    damping = self.joint_damping[k] if body == self.hand_id else 0.0
                    c.changeDynamics(body, k, jointDamping=damping)
                info = c.getDynamicsInfo(body, k)
                if info[1] != mu or info[5] != 0.0 or info[6] != 0.0 or info[7] != 0.0:
                    raise RuntimeError(f"PyBullet did not take the materials of link {k}: {info}")
        r = t.link_radius
        for k in range(4):
            c.changeDynamics(
                self.hand_id,
                k,
                localInertiaDiagonal=(0.5 * t.link_mass * r * r, t.link_inertia, t.link_inertia),
            )
        a, b = t.semi_axes
        d2 = OBJECT_DEPTH**2 / 12.0
        m = t.object_mass
        c.changeDynamics(
            self.object_id,
            self.OBJECT_LINK,
            localInertiaDiagonal=(m * (b * b / 4.0 + d2), t.object_inertia, m * (a * a / 4.0 + d2)),
        )
        # no motors, no damping
        c.setJointMotorControlArray(
            self.hand_id,
            list(range(4)),
            pybullet.VELOCITY_CONTROL,
            targetVelocities=[0.0] * 4,
            forces=[0.0] * 4,
        )
        c.setJointMotorControlArray(
            self.object_id,
            list(range(3)),
            pybullet.VELOCITY_CONTROL,
            targetVelocities=[0.0] * 3,
            forces=[0.0] * 3,
        )
        # only finger-object contacts
        for i in range(-1, 4):
            for j in range(i + 1, 4):
                c.setCollisionFilterPair(self.hand_id, self.hand_id, i, j, 0)
        for k in range(4):
            c.setCollisionFilterPair(self.hand_id, self.object_id, k, self.OBJECT_LINK, 1)
        for k in range(4):
            c.changeVisualShape(self.hand_id, k, rgbaColor=self._colors[k])
        if self.render:
            c.configureDebugVisualizer(pybullet.COV_ENABLE_RENDERING, 1)

    def _build_hand(self) -> int:
        t, c = self.task, self._bc
        L, r = t.link_length, t.link_radius
        col = c.createCollisionShape(
            pybullet.GEOM_CAPSULE,
            radius=r,
            height=L,
            collisionFramePosition=(0.5 * L, 0.0, 0.0),
            collisionFrameOrientation=_Y_TO_X,
        )
        vis = c.createVisualShape(
            pybullet.GEOM_CAPSULE,
            radius=r,
            length=L,
            visualFramePosition=(0.5 * L, 0.0, 0.0),
            visualFrameOrientation=_Y_TO_X,
            rgbaColor=_LINK_RGBA,
        )
        half = 0.5 * t.palm_length + 2.0 * r
        palm = c.createVisualShape(
            pybullet.GEOM_BOX,
            halfExtents=(half, 0.5 * OBJECT_DEPTH, r),
            visualFramePosition=(0.0, 0.0, -2.0 * r),
            rgbaColor=_PALM_RGBA,
        )
        bases = t.finger_bases
        positions = []
        for f in range(2):
            positions.append((float(bases[f][0]), 0.0, float(bases[f][1])))
            positions.append((L, 0.0, 0.0))
        return c.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=-1,
            baseVisualShapeIndex=palm,
            basePosition=(0.0, 0.0, 0.0),
            baseOrientation=_IDENTITY,
            linkMasses=[t.link_mass] * 4,
            linkCollisionShapeIndices=[col] * 4,
            linkVisualShapeIndices=[vis] * 4,
            linkPositions=positions,
            linkOrientations=[_IDENTITY] * 4,
            linkInertialFramePositions=[(t.link_com, 0.0, 0.0)] * 4,
            linkInertialFrameOrientations=[_IDENTITY] * 4,
            linkParentIndices=[0, 1, 0, 3],
            linkJointTypes=[pybullet.JOINT_REVOLUTE] * 4,
            linkJointAxis=[_AXIS] * 4,
        )

    def _build_object(self) -> int:
        t, c = self.task, self._bc
        a, b = t.semi_axes
        h = 0.5 * OBJECT_DEPTH
        hull, vv, idx = object_mesh(a, b, self.mesh_vertex_count)
        col = c.createCollisionShape(pybullet.GEOM_MESH, vertices=hull)
        vis = c.createVisualShape(
            pybullet.GEOM_MESH, vertices=vv, indices=idx, rgbaColor=_OBJECT_RGBA
        )
        # orientation marker along the body x axis, on a massless link welded to the ellipse
        marker = c.createVisualShape(
            pybullet.GEOM_BOX, halfExtents=(0.4 * a, 0.001, 0.003), rgbaColor=_MARKER_RGBA
        )
        return c.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=-1,
            baseVisualShapeIndex=-1,
            basePosition=(0.0, 0.0, 0.0),
            baseOrientation=_IDENTITY,
            linkMasses=[0.0, 0.0, t.object_mass, 0.0],
            linkCollisionShapeIndices=[-1, -1, col, -1],
            linkVisualShapeIndices=[-1, -1, vis, marker],
            linkPositions=[(0.0, 0.0, 0.0)] * 3 + [(0.5 * a, h + 0.002, 0.0)],
            linkOrientations=[_IDENTITY] * 4,
            linkInertialFramePositions=[(0.0, 0.0, 0.0)] * 4,
            linkInertialFrameOrientations=[_IDENTITY] * 4,
            linkParentIndices=[0, 1, 2, 3],
            linkJointTypes=[
                pybullet.JOINT_PRISMATIC,
                pybullet.JOINT_PRISMATIC,
                pybullet.JOINT_REVOLUTE,
                pybullet.JOINT_FIXED,
            ],
            linkJointAxis=[(1.0, 0.0, 0.0), (0.0, 0.0, 1.0), _AXIS, (0.0, 0.0, 0.0)],
        )

    # ------------------------------------------------------------------ state
    @staticmethod
    def _vec(name: str, value, size: int) -> np.ndarray:
        arr = np.asarray(value, dtype=float)
        if arr.shape != (size,) or not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be {size} finite numbers, got {value!r}")
        return arr

    def reset(self, q, theta, q_dot=None, theta_dot=None) -> None:
        """Rebuild the world and set the object pose and the joints (velocities default 0).

        Also sets the held joint torques to zero.

        Args:
            q: Object pose ``(x, z, phi)`` [m, m, rad].
            theta: Joint angles, shape (4,) [rad].
            q_dot: Object velocity, shape (3,); zeros if None.
            theta_dot: Joint velocities, shape (4,); zeros if None.
        """
        self._check_open()
        q = self._vec("q", q, 3)
        theta = self._vec("theta", theta, 4)
        qd = np.zeros(3) if q_dot is None else self._vec("q_dot", q_dot, 3)
        thd = np.zeros(4) if theta_dot is None else self._vec("theta_dot", theta_dot, 4)
        self._bc.resetSimulation()
        self._build()
        for j in range(4):
            self._bc.resetJointState(self.hand_id, j, float(theta[j]), float(thd[j]))
        for j in range(3):
            self._bc.resetJointState(self.object_id, j, float(q[j]), float(qd[j]))
        self._tau = np.zeros(4)

    def apply_torques(self, tau) -> None:
        """Set the joint torques, held until the next call (or :meth:`reset`).

        Args:
            tau: Joint torques, shape (4,) [N m], in the model's sign convention.
        """
        self._check_open()
        self._tau = self._vec("tau", tau, 4).copy()

    def step(self, n: int = 1) -> None:
        """Advance the simulation by ``n`` physics steps of ``task.dt``.

        Args:
            n: Number of steps (>= 0).
        """
        self._check_open()
        n = int(n)
        if n < 0:
            raise ValueError(f"n must be >= 0, got {n}")
        # bind the client's functions once: BulletClient.__getattr__ costs more than a step
        motor, sim_step = self._bc.setJointMotorControlArray, self._bc.stepSimulation
        hand, joints, mode = self.hand_id, [0, 1, 2, 3], pybullet.TORQUE_CONTROL
        forces = [float(v) for v in self._tau]
        for _ in range(n):
            motor(hand, joints, mode, forces=forces)
            sim_step()

    def object_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The object's pose and velocity.

        Returns:
            ``(q, q_dot)``, each shape (3,): ``(x, z, phi)`` and its rate.
        """
        self._check_open()
        states = self._bc.getJointStates(self.object_id, [0, 1, 2])
        return (np.array([s[0] for s in states]), np.array([s[1] for s in states]))

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The hand's joint angles and rates.

        Returns:
            ``(theta, theta_dot)``, each shape (4,).
        """
        self._check_open()
        states = self._bc.getJointStates(self.hand_id, [0, 1, 2, 3])
        return (np.array([s[0] for s in states]), np.array([s[1] for s in states]))

    def link_frame(self, k: int) -> tuple[np.ndarray, float]:
        """World pose of link ``k``'s frame (its proximal joint, x along the link).

        Args:
            k: Model link index 0..3.

        Returns:
            ``(origin, angle)``: the joint position ``(x, z)`` and the link's absolute angle.
        """
        self._check_open()
        # the centre-of-mass pose (st[0], st[1]) is double precision; Bullet's reported URDF
        # link frame (st[4], st[5]) goes through single precision, so derive it from the COM
        st = self._bc.getLinkState(self.hand_id, int(k), computeForwardKinematics=1)
        rot = np.array(self._bc.getMatrixFromQuaternion(st[1])).reshape(3, 3)
        origin = np.asarray(st[0]) - self.task.link_com * rot[:, 0]
        return np.array([origin[0], origin[2]]), math.atan2(rot[2, 0], rot[0, 0])

    def object_frame(self) -> tuple[np.ndarray, np.ndarray]:
        """World pose of the ellipse link's frame.

        Returns:
            ``(position, rotation)``: 3-vector and 3x3 rotation matrix (body to world).
        """
        self._check_open()
        st = self._bc.getLinkState(self.object_id, self.OBJECT_LINK, computeForwardKinematics=1)
        rot = np.array(self._bc.getMatrixFromQuaternion(st[1])).reshape(3, 3)
        return np.array(st[0]), rot  # the ellipse's frame is its inertial frame

    # ------------------------------------------------------------------ contacts
    def contacts(self) -> list[ContactRecord]:
        """Contact points between the finger links and the object after the last step.

        Bullet may keep several points per link in its contact manifold; each is one record.

        Returns:
            A list of :class:`ContactRecord`, sorted by link (stable within a link).
        """
        self._check_open()
        c = self._bc
        pts = c.getContactPoints(bodyA=self.hand_id, bodyB=self.object_id)
        if not pts:
            return []
        obj_state = c.getLinkState(
            self.object_id, self.OBJECT_LINK, computeLinkVelocity=1, computeForwardKinematics=1
        )
        link_states = {}
        out = []
        for cp in pts:
            k = int(cp[3])
            if k not in link_states:
                link_states[k] = c.getLinkState(
                    self.hand_id, k, computeLinkVelocity=1, computeForwardKinematics=1
                )
            pa, pb_ = np.asarray(cp[5]), np.asarray(cp[6])
            n_out = np.asarray(cp[7])  # normal on B (object) pointing toward A (link)
            N = -np.array([n_out[0], n_out[2]])
            T = np.array([-N[1], N[0]])
            d1, d2 = np.asarray(cp[11]), np.asarray(cp[13])
            f_link = cp[10] * d1 + cp[12] * d2  # friction on the link (body A)
            f_T = -float(f_link[0] * T[0] + f_link[2] * T[1])
            dv = _point_velocity(obj_state, pb_) - _point_velocity(link_states[k], pa)
            out.append(
                ContactRecord(
                    link=k,
                    point=np.array([pb_[0], pb_[2]]),
                    point_on_link=np.array([pa[0], pa[2]]),
                    normal=N,
                    tangent=T,
                    distance=float(cp[8]),
                    normal_force=float(cp[9]),
                    friction_force=f_T,
                    lateral_friction=(float(cp[10]), float(cp[12])),
                    lateral_friction_dirs=np.array([d1, d2]),
                    tangential_velocity=float(dv[0] * T[0] + dv[2] * T[1]),
                    normal_velocity=float(dv[0] * N[0] + dv[2] * N[1]),
                )
            )
        out.sort(key=lambda rec: rec.link)
        return out

    # ------------------------------------------------------------------ dynamics queries
    def mass_matrix(self, theta) -> np.ndarray:
        """The hand's joint-space inertia matrix from PyBullet (state unchanged).

        Args:
            theta: Joint angles, shape (4,).

        Returns:
            ``M``, shape (4, 4).
        """
        self._check_open()
        theta = self._vec("theta", theta, 4)
        return np.array(self._bc.calculateMassMatrix(self.hand_id, [float(v) for v in theta]))

    def inverse_dynamics(self, theta, theta_dot, theta_ddot) -> np.ndarray:
        """Joint torques for a motion of the free hand under gravity (no contact forces).

        Equals the model's ``M_a theta_dd + g_a``.

        Args:
            theta: Joint angles, shape (4,).
            theta_dot: Joint rates, shape (4,).
            theta_ddot: Joint accelerations, shape (4,).

        Returns:
            ``tau``, shape (4,).
        """
        self._check_open()
        args = [
            [float(v) for v in self._vec(name, value, 4)]
            for name, value in (
                ("theta", theta),
                ("theta_dot", theta_dot),
                ("theta_ddot", theta_ddot),
            )
        ]
        return np.array(self._bc.calculateInverseDynamics(self.hand_id, *args))

    # ------------------------------------------------------------------ rendering
    def set_link_colors(self, colors) -> None:
        """Colour the four links (kept across :meth:`reset`).

        Args:
            colors: Four RGBA tuples with entries in [0, 1], in model link order.
        """
        self._check_open()
        cols = [tuple(float(v) for v in col) for col in colors]
        if len(cols) != 4 or any(len(col) != 4 for col in cols):
            raise ValueError(f"colors must be 4 RGBA tuples, got {colors!r}")
        self._colors = cols
        for k, col in enumerate(cols):
            self._bc.changeVisualShape(self.hand_id, k, rgbaColor=col)

    def render_rgb(self, width: int = 480, height: int = 360) -> np.ndarray:
        """A headless image of the hand plane (palm at the top, hand x to the right).

        Args:
            width: Image width [px].
            height: Image height [px].

        Returns:
            RGB image, ``uint8`` array of shape (height, width, 3).
        """
        self._check_open()
        t = self.task
        reach = 2.0 * t.link_length
        cx, cz = 0.0, 0.5 * (reach - t.link_radius) * 0.9
        span = 1.1 * reach + 0.5 * t.palm_length  # vertical field to show
        fov = 40.0
        dist = 0.5 * span / math.tan(math.radians(0.5 * fov))
        view = self._bc.computeViewMatrix(
            cameraEyePosition=(cx, dist, cz),
            cameraTargetPosition=(cx, 0.0, cz),
            cameraUpVector=(0.0, 0.0, -1.0),
        )
        proj = self._bc.computeProjectionMatrixFOV(
            fov=fov, aspect=width / height, nearVal=0.1 * dist, farVal=3.0 * dist
        )
        img = self._bc.getCameraImage(
            int(width),
            int(height),
            viewMatrix=view,
            projectionMatrix=proj,
            renderer=pybullet.ER_TINY_RENDERER,
        )
        rgba = np.asarray(img[2], dtype=np.uint8).reshape(int(height), int(width), 4)
        return np.ascontiguousarray(rgba[:, :, :3])

    # ------------------------------------------------------------------ lifetime
    def close(self) -> None:
        """Disconnect from PyBullet; calling it again does nothing."""
        bc, self._bc = self._bc, None
        if bc is not None:
            try:
                bc.disconnect()
            except pybullet.error:
                pass

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001 - never raise from a finalizer
            pass

    def __enter__(self) -> GraspScene:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
