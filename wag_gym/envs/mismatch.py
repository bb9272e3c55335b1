"""Model-plant mismatch: a PyBullet plant that differs from the model the planner uses.

With ``mismatch`` on (:class:`~wag_gym.envs.WholeArmGraspEnv`, the ``*Mismatch*`` ids), each
reset draws a :class:`PlantDraw` from the env's ``np_random`` (so ``reset(seed=...)`` fixes it)
within :class:`MismatchRanges`. Only the PyBullet plant sees it
(:class:`~wag_gym.envs.physics.PyBulletPhysics`): its scene is built from
:meth:`PlantDraw.plant_task` with the drawn joint damping, and its actuators add the drawn torque
noise. The model of the inverse problem, the masks, the planners and the observation keep the
env's task. The ranges and why (docs/modeling.md §7):

=======================  ======================  ================================================
quantity                 default range           why
=======================  ======================  ================================================
object mass              x U(0.85, 1.15)         a grasped object's mass is rarely known to
                                                 better than +-15 % (the issue's figure)
object inertia           x U(0.85, 1.15),        its mass distribution independently of its mass
                         independent of the mass (a non-uniform fill)
friction ``mu``          x U(0.75, 1.25), one    +-25 %: Coulomb friction of a pad on an object
                         factor for every link   varies by this much with surface and wear
                         (``mu`` and ``link_mu``)
link radius              + U(-2, 2) mm, all four a finger cover's thickness, its compression
                         links alike             under load (+-2 mm of the 10 mm capsule)
joint damping            U(0, 0.05) N m s/rad    viscous friction of a small geared joint; at
                         per joint               the plans' ~1 rad/s it is up to 0.05 N m, about
                                                 1 % of the holding torques
torque noise             Gaussian, sigma 2 % of  actuator torque ripple and current-sensing error
                         the torque + 0.05 N m,  of a torque-controlled joint; 0.05 N m is about
                         white at the 1 kHz step 1 % of the default task's holding torques
=======================  ======================  ================================================
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from wag_gym.task import TaskParams

__all__ = ["MismatchRanges", "PlantDraw", "NOMINAL_PLANT", "draw_plant", "check_mismatch"]


@dataclass(frozen=True)
class MismatchRanges:
    """The ranges of the per-episode plant draw (the table of the module docstring).

    Attributes:
        object_mass: Relative half-width of the object mass factor, ``U(1 - w, 1 + w)``.
        object_inertia: Relative half-width of the object inertia factor (independent draw).
        mu: Relative half-width of the friction factor.
        link_radius: Half-width of the link radius offset [m], one offset for all four links.
        joint_damping: ``(low, high)`` of the viscous damping of each joint [N m s/rad].
        torque_noise_relative: Standard deviation of the torque noise relative to the torque.
        torque_noise_absolute: Standard deviation of its constant part [N m].

    Raises:
        ValueError: for a negative or non-finite value, a relative half-width of 1 or more, or
            ``joint_damping`` not an ordered pair ``0 <= low <= high``.
    """

    object_mass: float = 0.15
    object_inertia: float = 0.15
    mu: float = 0.25
    link_radius: float = 0.002
    joint_damping: tuple[float, float] = (0.0, 0.05)
    torque_noise_relative: float = 0.02
    torque_noise_absolute: float = 0.05

    def __post_init__(self) -> None:
        for name in ("object_mass", "object_inertia", "mu", "link_radius"):
            value = getattr(self, name)
            limit = math.inf if name == "link_radius" else 1.0
            if not (_finite_number(value) and 0.0 <= value < limit):
                raise ValueError(
                    f"MismatchRanges.{name} must be a finite half-width in [0, {limit:g}), got "
                    f"{value!r}"
                )
        for name in ("torque_noise_relative", "torque_noise_absolute"):
            value = getattr(self, name)
            if not (_finite_number(value) and value >= 0.0):
                raise ValueError(
                    f"MismatchRanges.{name} must be a finite standard deviation >= 0, got {value!r}"
                )
        try:
            low, high = (float(v) for v in self.joint_damping)
            ok = math.isfinite(low) and math.isfinite(high) and 0.0 <= low <= high
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ValueError(
                "MismatchRanges.joint_damping must be (low, high) with 0 <= low <= high "
                f"[N m s/rad], got {self.joint_damping!r}"
            )
        object.__setattr__(self, "joint_damping", (low, high))


def _finite_number(value) -> bool:
    return (
        isinstance(value, (int, float, np.floating, np.integer))
        and not isinstance(value, bool)
        and math.isfinite(value)
    )


@dataclass(frozen=True)
class PlantDraw:
    """One episode's plant (a draw of :func:`draw_plant`).

    Attributes:
        object_mass_scale: Factor on the object mass.
        object_inertia_scale: Factor on the object inertia.
        mu_scale: Factor on the friction coefficient, every link's alike (``mu`` and, when set,
            each of ``link_mu``).
        link_radius_offset: Added to the link radius [m].
        joint_damping: Viscous damping of each joint [N m s/rad], shape (4,) as a tuple.
        torque_noise_relative: Standard deviation of the torque noise relative to the torque.
        torque_noise_absolute: Standard deviation of its constant part [N m].
        noise_seed: Seed of the torque noise generator of the episode.

    Raises:
        ValueError: for a scale that is not a finite number > 0, a non-finite offset, a
            damping or noise that is not finite and >= 0, or a noise seed that is not an
            integer >= 0 (what a draw of :func:`draw_plant` always satisfies).
    """

    object_mass_scale: float
    object_inertia_scale: float
    mu_scale: float
    link_radius_offset: float
    joint_damping: tuple[float, float, float, float]
    torque_noise_relative: float
    torque_noise_absolute: float
    noise_seed: int

    def __post_init__(self) -> None:
        for name in ("object_mass_scale", "object_inertia_scale", "mu_scale"):
            value = getattr(self, name)
            if not (_finite_number(value) and value > 0.0):
                raise ValueError(f"PlantDraw.{name} must be a finite factor > 0, got {value!r}")
        if not _finite_number(self.link_radius_offset):
            raise ValueError(
                f"PlantDraw.link_radius_offset must be a finite offset [m], got "
                f"{self.link_radius_offset!r}"
            )
        damping = tuple(self.joint_damping) if np.ndim(self.joint_damping) == 1 else ()
        if len(damping) != 4 or not all(_finite_number(v) and v >= 0.0 for v in damping):
            raise ValueError(
                "PlantDraw.joint_damping must be 4 finite values >= 0 [N m s/rad], got "
                f"{self.joint_damping!r}"
            )
        object.__setattr__(self, "joint_damping", tuple(float(v) for v in damping))
        for name in ("torque_noise_relative", "torque_noise_absolute"):
            value = getattr(self, name)
            if not (_finite_number(value) and value >= 0.0):
                raise ValueError(f"PlantDraw.{name} must be a finite value >= 0, got {value!r}")
        seed = self.noise_seed
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"PlantDraw.noise_seed must be an integer >= 0, got {seed!r}")

    def plant_task(self, task: TaskParams) -> TaskParams:
        """The plant's task: ``task`` with the drawn object mass, inertia, friction (every
        link's coefficient times ``mu_scale``) and link radius (everything else, the poses and
        the time step among them, unchanged)."""
        return task.replace(
            object_mass=task.object_mass * self.object_mass_scale,
            object_inertia=task.object_inertia * self.object_inertia_scale,
            mu=task.mu * self.mu_scale,
            link_mu=(
                None if task.link_mu is None else tuple(v * self.mu_scale for v in task.link_mu)
            ),
            link_radius=task.link_radius + self.link_radius_offset,
        )

    def as_dict(self) -> dict:
        """The draw as a JSON-serialisable dict (``info["plant"]``)."""
        d = asdict(self)
        d["joint_damping"] = list(self.joint_damping)
        return d


#: The model's own plant: every factor 1, no offset, damping or noise (a fixed plant of it
#: executes as the env without mismatch); ``dataclasses.replace`` it to set one quantity.
NOMINAL_PLANT = PlantDraw(1.0, 1.0, 1.0, 0.0, (0.0, 0.0, 0.0, 0.0), 0.0, 0.0, 0)


def draw_plant(ranges: MismatchRanges, rng: np.random.Generator) -> PlantDraw:
    """Draw an episode's plant within ``ranges`` (uniform factors and offsets, a noise seed).

    The draw takes ten numbers from ``rng`` in a fixed order (mass, inertia, friction, radius,
    the four dampings, the noise seed), so it is a pure function of the generator's state.

    Args:
        ranges: The ranges.
        rng: The generator (the env's ``np_random``).

    Returns:
        The :class:`PlantDraw`.
    """

    def factor(width: float) -> float:
        return float(rng.uniform(1.0 - width, 1.0 + width))

    mass = factor(ranges.object_mass)
    inertia = factor(ranges.object_inertia)
    mu = factor(ranges.mu)
    radius = float(rng.uniform(-ranges.link_radius, ranges.link_radius))
    low, high = ranges.joint_damping
    damping = tuple(float(v) for v in rng.uniform(low, high, size=4))
    seed = int(rng.integers(0, 2**63 - 1))
    return PlantDraw(
        mass,
        inertia,
        mu,
        radius,
        damping,
        ranges.torque_noise_relative,
        ranges.torque_noise_absolute,
        seed,
    )


def check_mismatch(value) -> MismatchRanges | PlantDraw | None:
    """The env's ``mismatch`` argument: ``False``/None (off), ``True`` (the default ranges), a
    :class:`MismatchRanges` or a :class:`PlantDraw` (a fixed plant, the same at every reset).

    Raises:
        ValueError: for anything else.
    """
    if value is None or value is False or value is np.False_:
        return None
    if value is True or value is np.True_:
        return MismatchRanges()
    if isinstance(value, (MismatchRanges, PlantDraw)):
        return value
    raise ValueError(
        "mismatch must be False, True, a wag_gym.envs.mismatch.MismatchRanges or a fixed "
        f"wag_gym.envs.mismatch.PlantDraw, got {value!r}"
    )
