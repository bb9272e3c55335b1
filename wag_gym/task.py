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
  "lifts the object up toward the palm" (modeling notes).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["TaskParams", "DEFAULT_TASK", "packed_index"]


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


@dataclass(frozen=True)
class TaskParams:
    """The planar whole-arm grasp system of the paper's section 5 and its task.

    Defaults are the paper's numbers (section 5, "Simulation results") unless stated otherwise.

    Attributes:
        link_length: Length of every finger link [m]. Paper: 0.30 m.
        link_mass: Mass of every finger link [kg]. Paper: 0.5 kg.
        link_inertia: Inertia of every link about its centre of mass [kg m^2]. Paper: 1.67e-3
            (this is m l^2 / 12 for l = 0.20 m, not 0.30 m; taken as given, see modeling notes).
        link_com: Distance from a link's proximal joint to its centre of mass [m]. Paper: not
            given; mid-link (0.15 m) per the modeling notes.
        link_radius: Capsule radius of every link [m]. Paper: zero (lines); 10 mm here because a
            real finger has thickness and PyBullet needs it (mechanics issue).
        palm_length: Distance between the two first joints [m]. Paper: 0.20 m.
        semi_axes: Ellipse semi-axes ``(a, b)`` [m], ``a`` along the body x axis. Paper: full axes
            0.37 m and 0.30 m.
        object_mass: Object mass [kg]. Paper: 3.00 kg.
        object_inertia: Object inertia about its centre [kg m^2]. Paper: 4.25e-2, which equals
            ``m (a^2 + b^2) / 4`` (modeling notes).
        mu: Coulomb friction coefficient at every contact. Paper: 0.2.
        gravity: Gravity acceleration in the hand frame ``(g_x, g_z)`` [m/s^2]. Default
            ``(0, 9.81)``: away from the palm (modeling notes).
        q_start: Initial object pose ``(x, z, phi)`` [m, m, rad]. Paper: (0, 0.30 m, 20 deg).
        q_goal: Goal object pose. Paper: (0, 0.15 m, 0 deg).
        t_goal: Duration of the task [s]. Paper: 2 s.
        dt: Time step of the inverse problem [s]. Not in the paper; 1 ms, the PyBullet step.
        initial_contacts: Links touching the object at t = 0 (link numbering above). Paper: the
            second link of each finger.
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
            raise ValueError(f"mu must be >= 0, got {self.mu!r}")
        com = _finite("link_com", self.link_com)
        if not 0.0 <= com <= self.link_length:
            raise ValueError(f"link_com must lie in [0, link_length={self.link_length}], got {com}")
        object.__setattr__(self, "link_com", com)
        axes = _vector("semi_axes", self.semi_axes, 2)
        if min(axes) <= 0.0:
            raise ValueError(f"semi_axes must be > 0, got {self.semi_axes!r}")
        object.__setattr__(self, "semi_axes", axes)
        object.__setattr__(self, "gravity", _vector("gravity", self.gravity, 2))
        object.__setattr__(self, "q_start", _vector("q_start", self.q_start, 3))
        object.__setattr__(self, "q_goal", _vector("q_goal", self.q_goal, 3))
        if self.dt > self.t_goal / 10:
            raise ValueError(f"dt={self.dt} must be at most t_goal/10 = {self.t_goal / 10}")
        contacts = tuple(sorted(set(int(k) for k in self.initial_contacts)))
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

    def replace(self, **changes) -> TaskParams:
        """A copy with some fields changed (validated like the constructor)."""
        return dataclasses.replace(self, **changes)

    def packed(self) -> np.ndarray:
        """The parameters as one float64 vector for the compiled kernels (see ``packed_index``)."""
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
        p[P_MU] = self.mu
        p[P_R] = self.link_radius
        p[P_GX], p[P_GZ] = self.gravity
        return p


# Layout of TaskParams.packed(); per-link entries are indexed by link 0..3.
P_LEN, P_MASS, P_INERTIA, P_COM = 0, 4, 8, 12
P_BASE_X, P_BASE_Z = 16, 18
P_A, P_B, P_MO, P_IO, P_MU, P_R, P_GX, P_GZ = 20, 21, 22, 23, 24, 25, 26, 27
_N_PACKED = 28


def packed_index() -> dict[str, int]:
    """Names and offsets of the packed parameter vector (for debugging and tests)."""
    return {k: v for k, v in globals().items() if k.startswith("P_")}


DEFAULT_TASK = TaskParams()
