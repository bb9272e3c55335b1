"""Task parameters: one frozen, typed description of the hand, the object and the task.

Every number that the model, the PyBullet scene and the planner use comes from one
:class:`TaskParams` instance; nothing else in the package holds a second copy.

Frames and conventions (documented once, used everywhere)
---------------------------------------------------------
* **Hand frame**: origin at the palm midpoint, ``x`` along the palm, ``z`` from the palm toward
  the object. The paper's system lives in this vertical x-z plane.
* **Angles** are counter-clockwise in the x-z plane, i.e. positive rotation turns ``+x`` toward
  ``+z``. ``R(phi) = [[cos, -sin], [sin, cos]]`` maps body coordinates to hand coordinates.
* **Object pose** ``q = (x, z, phi)``: centre of the ellipse and the angle of its body ``x`` axis
  (the semi-axis ``a``) from the hand ``x`` axis.
* **Joints** ``theta = (theta1, theta2, theta3, theta4)`` = (finger 1 joint 1, finger 1 joint 2,
  finger 2 joint 1, finger 2 joint 2). Each joint 1 is the absolute angle of link 1 from ``+x``
  toward ``+z``; each joint 2 is relative to link 1. Finger 1 is the one at ``x = -palm/2``.
* **Links** are numbered 0..3 = (finger 1 link 1, finger 1 link 2, finger 2 link 1, finger 2
  link 2), the order of the canonical mode string (see :mod:`wag_gym.modes`).
* **Gravity** is a vector in the hand frame. The default ``(0, +9.81)`` pulls the object away
  from the palm: the palm is on top and the fingers reach down around the object, and the task
  "lifts the object up toward the palm" (docs/modeling.md §2).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["TaskParams", "DEFAULT_TASK", "ADMISSIBLE", "MAX_STEPS", "MAX_GRAVITY"]


def _finite(name: str, value: float) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


def _positive(name: str, value: float) -> float:
    value = _finite(name, value)
    if value <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return value


def _vector(name: str, value, size: int) -> tuple[float, ...]:
    arr = np.asarray(value, dtype=float) if not isinstance(value, str) else None
    if arr is None or arr.shape != (size,):
        raise ValueError(f"{name} must be a sequence of {size} numbers, got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return tuple(float(v) for v in arr)


#: Largest number of time steps ``t_goal / dt`` of a task: bounds the memory and time of a plan
#: over ``[0, t_goal]`` (the inverse problem stores about 0.5 KB per step).
MAX_STEPS = 100_000

#: Admissible ranges ``(low, high, low_open, unit)`` of the scalar fields (closed above).
ADMISSIBLE: dict[str, tuple[float, float, bool, str]] = {
    "link_length": (0.01, 2.0, False, "m"),
    "link_mass": (0.0, 100.0, True, "kg"),
    "link_inertia": (0.0, 100.0, True, "kg m^2"),
    "link_radius": (0.0, 0.05, False, "m"),
    "palm_length": (0.01, 2.0, False, "m"),
    "semi_axes": (0.01, 1.0, False, "m"),
    "object_mass": (0.0, 100.0, True, "kg"),
    "object_inertia": (0.0, 100.0, True, "kg m^2"),
    "mu": (0.0, 2.0, False, ""),
    "t_goal": (0.0, 10.0, True, "s"),
    "dt": (1e-4, 1e-2, False, "s"),
}
#: Largest admissible norm of ``gravity`` [m/s^2] (about 10 g).
MAX_GRAVITY = 100.0


def _range_text(name: str) -> str:
    lo, hi, lo_open, unit = ADMISSIBLE[name]
    return f"{'(' if lo_open else '['}{lo:g}, {hi:g}]" + (f" {unit}" if unit else "")


def _each_in_range(field: str, given, values, range_name: str, what: str) -> None:
    """Every entry of the vector field ``field`` (``values``, as given ``given``) within
    :data:`ADMISSIBLE` ``[range_name]`` (one-line ``ValueError`` naming ``what`` is bounded)."""
    lo, hi = ADMISSIBLE[range_name][:2]
    for value in values:
        if not lo <= value <= hi:
            raise ValueError(
                f"{field} = {given!r}: {value!r} is outside the admissible range "
                f"{_range_text(range_name)} of {what}"
            )


def _in_range(name: str, value: float) -> float:
    """``value`` checked against :data:`ADMISSIBLE` (one-line ``ValueError`` naming the field)."""
    lo, hi, lo_open, _ = ADMISSIBLE[name]
    if lo_open and lo == 0.0 and value <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r} (admissible: {_range_text(name)})")
    if (value <= lo if lo_open else value < lo) or value > hi:
        raise ValueError(f"{name} = {value!r} is outside its admissible range {_range_text(name)}")
    return value


@dataclass(frozen=True)
class TaskParams:
    """The planar whole-arm grasp system of the paper's section 5 and its task.

    Defaults are the paper's numbers (section 5, "Simulation results") unless stated otherwise.
    Every field has an admissible range ("Admissible: ..." below, :data:`ADMISSIBLE`); the
    constructor and :meth:`replace` raise a one-line ``ValueError`` naming the field, the value
    and the range outside it. The ranges admit the paper's task, the randomized family
    (:data:`wag_gym.envs.tasks.RANGES`) and wider families (goal rotations of +-45 deg, goal
    shifts of +-5 cm, mu 0.1-0.4), and bound the work of any accepted task: at most
    :data:`MAX_STEPS` time steps over ``[0, t_goal]``.

    Attributes:
        link_length: Length of every finger link [m]. Paper: 0.30 m. Admissible: [0.01, 2] m.
        link_mass: Mass of every finger link [kg]. Paper: 0.5 kg. Admissible: (0, 100] kg.
        link_inertia: Inertia of every link about its centre of mass [kg m^2]. Paper: 1.67e-3
            (this is m l^2 / 12 for l = 0.20 m, not 0.30 m; taken as given, docs/modeling.md).
            Admissible: (0, 100] kg m^2.
        link_com: Distance from a link's proximal joint to its centre of mass [m]. Paper: not
            given; mid-link (0.15 m) per docs/modeling.md. Admissible: [0, link_length].
        link_radius: Capsule radius of every link [m]. Paper: zero (lines); 10 mm here because a
            real finger has thickness and PyBullet needs it (mechanics issue). Admissible:
            [0, 0.05] m (the PyBullet scene needs > 0).
        palm_length: Distance between the two first joints [m]. Paper: 0.20 m. Admissible:
            [0.01, 2] m.
        semi_axes: Ellipse semi-axes ``(a, b)`` [m], ``a`` along the body x axis. Paper: full axes
            0.37 m and 0.30 m. Admissible: each in [0.01, 1] m.
        object_mass: Object mass [kg]. Paper: 3.00 kg. Admissible: (0, 100] kg.
        object_inertia: Object inertia about its centre [kg m^2]. Paper: 4.25e-2, which equals
            ``m (a^2 + b^2) / 4`` (docs/modeling.md). Admissible: (0, 100] kg m^2.
        mu: Coulomb friction coefficient at every contact (of every link when ``link_mu`` is
            None). Paper: 0.2. Admissible: [0, 2] (0: frictionless, which admits no initial
            grasp).
        link_mu: Per-link Coulomb coefficients ``(f1l1, f1l2, f2l1, f2l2)`` (link numbering
            above), or None: every link has ``mu``, bit for bit as without the field. Not in the
            paper (one ``mu`` for every contact); issue 14's padded distal link and smooth
            proximal one. A contact's friction pyramid (eq. 4-5) and, when it slides, its
            friction force (eq. 9-11, 19) use its own link's value (docs/modeling.md §4).
            When set, ``mu`` is not used by the model. Admissible: each in [0, 2], as ``mu``.
        gravity: Gravity acceleration in the hand frame ``(g_x, g_z)`` [m/s^2]. Default
            ``(0, 9.81)``: away from the palm (docs/modeling.md). Admissible: norm at most
            :data:`MAX_GRAVITY` (100 m/s^2, about 10 g), any direction.
        q_start: Initial object pose ``(x, z, phi)`` [m, m, rad]. Paper: (0, 0.30 m, 20 deg).
            Admissible: ``phi`` in [-pi, pi]; the centre on the fingers' side of the palm
            (``z > 0``) and within the hand's reach, at most ``palm_length / 2 + 2 link_length
            + link_radius + max(a, b)`` from the palm midpoint (farther, no link can touch it).
        q_goal: Goal object pose. Paper: (0, 0.15 m, 0 deg). Admissible: as ``q_start``.
        t_goal: Duration of the task [s]. Paper: 2 s. Admissible: (0, 10] s.
        dt: Time step of the inverse problem [s]. Not in the paper; 1 ms, the PyBullet step.
            Admissible: [1e-4, 1e-2] s, at most ``t_goal / 10``, and ``t_goal / dt`` at most
            :data:`MAX_STEPS` (100,000) steps.
        initial_contacts: Links touching the object at t = 0 (link numbering above). Paper: the
            second link of each finger. Admissible: a non-empty set of link indices in 0..3.
    """

    link_length: float = 0.30
    link_mass: float = 0.5
    link_inertia: float = 1.67e-3
    link_com: float = 0.15
    link_radius: float = 0.010
    palm_length: float = 0.20
    semi_axes: tuple[float, float] = (0.185, 0.15)
    object_mass: float = 3.0
    object_inertia: float = 4.25e-2
    mu: float = 0.2
    gravity: tuple[float, float] = (0.0, 9.81)
    q_start: tuple[float, float, float] = (0.0, 0.30, math.radians(20.0))
    q_goal: tuple[float, float, float] = (0.0, 0.15, 0.0)
    t_goal: float = 2.0
    dt: float = 1e-3
    initial_contacts: tuple[int, ...] = field(default=(1, 3))
    link_mu: tuple[float, float, float, float] | None = None

    def __post_init__(self) -> None:
        for name in (
            "link_length",
            "link_mass",
            "link_inertia",
            "palm_length",
            "object_mass",
            "object_inertia",
            "t_goal",
            "dt",
        ):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))
        object.__setattr__(self, "link_radius", _finite("link_radius", self.link_radius))
        if self.link_radius < 0.0:
            raise ValueError(f"link_radius must be >= 0, got {self.link_radius!r}")
        object.__setattr__(self, "mu", _finite("mu", self.mu))
        if self.mu < 0.0:
            raise ValueError(f"mu must be >= 0, got {self.mu!r} (admissible: {_range_text('mu')})")
        if self.link_mu is not None:
            try:
                link_mu = _vector("link_mu", self.link_mu, 4)
            except ValueError as exc:
                raise ValueError(
                    f"{exc} (one coefficient per link 0..3, each in {_range_text('mu')}, or None)"
                ) from None
            what = "each link's friction coefficient"
            _each_in_range("link_mu", self.link_mu, link_mu, "mu", what)
            object.__setattr__(self, "link_mu", link_mu)
        if self.dt > self.t_goal / 10:
            raise ValueError(f"dt={self.dt} must be at most t_goal/10 = {self.t_goal / 10}")
        for name in ADMISSIBLE:
            if name != "semi_axes":
                _in_range(name, getattr(self, name))
        com = _finite("link_com", self.link_com)
        if not 0.0 <= com <= self.link_length:
            raise ValueError(f"link_com must lie in [0, link_length={self.link_length}], got {com}")
        object.__setattr__(self, "link_com", com)
        axes = _vector("semi_axes", self.semi_axes, 2)
        if min(axes) <= 0.0:
            raise ValueError(f"semi_axes must be > 0, got {self.semi_axes!r}")
        _each_in_range("semi_axes", self.semi_axes, axes, "semi_axes", "each semi-axis")
        object.__setattr__(self, "semi_axes", axes)
        gravity = _vector("gravity", self.gravity, 2)
        if math.hypot(*gravity) > MAX_GRAVITY:
            raise ValueError(
                f"gravity = {self.gravity!r} has norm {math.hypot(*gravity):.6g} m/s^2, more "
                f"than the admissible {MAX_GRAVITY:g} m/s^2"
            )
        object.__setattr__(self, "gravity", gravity)
        reach = 0.5 * self.palm_length + 2.0 * self.link_length + self.link_radius + max(axes)
        for name in ("q_start", "q_goal"):
            pose = _vector(name, getattr(self, name), 3)
            x, z, phi = pose
            if not -math.pi <= phi <= math.pi:
                raise ValueError(f"{name} = {pose!r}: phi = {phi!r} rad must lie in [-pi, pi]")
            if not z > 0.0:
                raise ValueError(
                    f"{name} = {pose!r}: z = {z!r} m must be > 0 (the object on the fingers' "
                    f"side of the palm)"
                )
            if math.hypot(x, z) > reach:
                raise ValueError(
                    f"{name} = {pose!r}: the centre is {math.hypot(x, z):.6g} m from the palm "
                    f"midpoint, beyond the hand's reach of {reach:.6g} m (palm_length / 2 + "
                    f"2 link_length + link_radius + max(semi_axes))"
                )
            object.__setattr__(self, name, pose)
        if round(self.t_goal / self.dt) > MAX_STEPS:
            raise ValueError(
                f"t_goal / dt = {self.t_goal} / {self.dt} is {round(self.t_goal / self.dt)} time "
                f"steps, more than the admissible {MAX_STEPS}; use a larger dt or a shorter t_goal"
            )
        try:
            contacts = tuple(sorted(set(int(k) for k in self.initial_contacts)))
        except (TypeError, ValueError):
            contacts = ()
        if not contacts or any(k not in range(4) for k in contacts):
            raise ValueError(
                f"initial_contacts must be a non-empty set of link indices in 0..3, "
                f"got {self.initial_contacts!r}"
            )
        object.__setattr__(self, "initial_contacts", contacts)

    # ----------------------------------------------------------------- derived quantities
    @property
    def finger_bases(self) -> np.ndarray:
        """Positions of the two first joints in the hand frame, shape (2, 2): rows (x, z)."""
        h = 0.5 * self.palm_length
        return np.array([[-h, 0.0], [h, 0.0]])

    @property
    def link_friction(self) -> tuple[float, float, float, float]:
        """The friction coefficient of each link 0..3: ``link_mu``, or ``mu`` at every link."""
        return (self.mu,) * 4 if self.link_mu is None else self.link_mu

    def replace(self, **changes) -> TaskParams:
        """A copy with some fields changed (validated like the constructor)."""
        return dataclasses.replace(self, **changes)

    def packed(self) -> np.ndarray:
        """The parameters as one float64 vector for the compiled kernels (the ``P_*`` offsets)."""
        p = np.zeros(_N_PACKED)
        p[P_LEN : P_LEN + 4] = self.link_length
        p[P_MASS : P_MASS + 4] = self.link_mass
        p[P_INERTIA : P_INERTIA + 4] = self.link_inertia
        p[P_COM : P_COM + 4] = self.link_com
        bases = self.finger_bases
        p[P_BASE_X : P_BASE_X + 2] = bases[:, 0]
        p[P_BASE_Z : P_BASE_Z + 2] = bases[:, 1]
        p[P_A], p[P_B] = self.semi_axes
        p[P_MO] = self.object_mass
        p[P_IO] = self.object_inertia
        p[P_MU : P_MU + 4] = self.link_friction
        p[P_R] = self.link_radius
        p[P_GX], p[P_GZ] = self.gravity
        return p


# Layout of TaskParams.packed(); per-link entries (P_LEN, P_MASS, P_INERTIA, P_COM, P_MU) are
# indexed by link 0..3. Slot 24 held the one mu before per-link friction and is unused: numba's
# on-disk cache bakes these offsets into the compiled code of every module that reads them and
# re-compiles a module only when its own source changes, so an offset that moved would be read
# at its old place by a module whose cache predates the move (contact.py, hand.py). Offsets
# therefore never move; a new entry goes at the end.
P_LEN, P_MASS, P_INERTIA, P_COM = 0, 4, 8, 12
P_BASE_X, P_BASE_Z = 16, 18
P_A, P_B, P_MO, P_IO, P_R, P_GX, P_GZ = 20, 21, 22, 23, 25, 26, 27
P_MU = 28
_N_PACKED = 32


DEFAULT_TASK = TaskParams()
