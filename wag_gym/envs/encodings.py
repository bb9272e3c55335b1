"""Action encodings of WholeArmGrasp-v0 for Stable-Baselines3 and hybrid-action agents.

SB3 cannot train on ``Tuple``/``Dict`` actions. Each encoding is a ``gymnasium.ActionWrapper``
that replaces the action space and turns its actions into the native ``(mode index, switching
fraction)`` of :class:`~wag_gym.envs.WholeArmGraspEnv`, so it applies to any variant, the
registered ones or a user's own::

    env = BoxActions(gym.make("WholeArmGrasp-v0", physics="model", task=my_task))

* :class:`BoxActions` - ``Box(-1, 1, (17,))``: 16 mode scores decoded by ``argmax`` (over the
  modes :meth:`action_masks` allows, unless ``masked_decoding=False``) and the switching fraction
  ``u = (x + 1) / 2``. Not ``gymnasium.spaces.utils.unflatten``, which decodes a one-hot vector
  by its first non-zero entry. For PPO, SAC, TD3, A2C.
* :class:`DiscreteActions` - ``Discrete(16 K)``: index ``m K + j`` is mode ``m`` with switching
  fraction ``j / (K - 1)`` (``K`` bins, default 5: u in {0, .25, .5, .75, 1}); with
  :meth:`~DiscreteActions.action_masks` for DQN and MaskablePPO (sb3-contrib).
* :class:`ParameterizedActions` - ``Tuple(Discrete(16), Tuple(Box(0, 1, (1,)) x 16))``: a mode
  and one switching fraction per mode, the form P-DQN / MP-DQN agents use.

With ``redundancy=True`` on the native env each encoding also carries the ``null_motion``
decision in [-1, 1]: the Box gets an 18th entry (``null_motion`` as given, clipped), the
Discrete one ``L = len(null_levels)`` levels per time bin (``Discrete(16 K L)``, index
``(m K + j) L + l``; the default ``null_levels=(0.0,)`` keeps today's ``16 K`` indices), the
parameterized one a ``Box([0, -1], [1, 1])`` per mode. The wrappers read ``redundancy`` from
``env.unwrapped``.

The decoders are also plain functions (:func:`decode_box`, :func:`decode_discrete`), which a
trained agent uses to act on the native env whatever id it was trained on. The ``make_*``
factories are the registered ids' entry points.

**The flat hybrid layout.** A hybrid-action agent (``agents.hybrid``'s HybridPPO) keeps its
actions in a flat ``Box`` (:func:`hybrid_box`): ``[mode, y_1 .. y_d]``, the mode index as a
number and the chosen mode's ``d`` parameters scaled to [-1, 1]. :func:`decode_hybrid` turns it
into an element of the hybrid space it was made from (the native ``Tuple(Discrete(16), Box)`` or
the parameterized one, which share the layout), so the harness decodes such an agent on the
native env like the Box and Discrete ones.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from wag_gym.envs.whole_arm_grasp import WholeArmGraspEnv
from wag_gym.modes import N_MODES

__all__ = [
    "BoxActions",
    "DiscreteActions",
    "ParameterizedActions",
    "decode_box",
    "decode_discrete",
    "encode_discrete",
    "bin_fractions",
    "native_action_of",
    "check_null_levels",
    "hybrid_box",
    "hybrid_box_dims",
    "decode_hybrid",
    "make_box_env",
    "make_discrete_env",
    "make_parameterized_env",
]


def native_action_of(
    mode: int, frac: float, null_motion: float | None = None
) -> tuple[int, np.ndarray]:
    """The native action ``(mode, np.array([frac]))``, the fraction clipped to [0, 1]; with
    ``null_motion`` (``redundancy=True``) ``(mode, np.array([frac, null_motion]))``, it clipped
    to [-1, 1]."""
    frac = min(max(float(frac), 0.0), 1.0)
    if null_motion is None:
        return int(mode), np.array([frac])
    return int(mode), np.array([frac, min(max(float(null_motion), -1.0), 1.0)])


def check_null_levels(null_levels) -> tuple[float, ...]:
    """The Discrete encoding's ``null_motion`` levels: distinct finite numbers in [-1, 1].

    Raises:
        ValueError: for anything else (an empty set, a duplicate, a value out of range).
    """
    try:
        levels = tuple(float(v) for v in null_levels)
        ok = (
            len(levels) >= 1
            and not any(isinstance(v, (bool, np.bool_)) for v in null_levels)
            and all(math.isfinite(v) and -1.0 <= v <= 1.0 for v in levels)
            and len(set(levels)) == len(levels)
        )
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(
            f"null_levels must be distinct numbers in [-1, 1] (at least one), got {null_levels!r}"
        )
    return levels


def decode_box(action, masks: np.ndarray | None = None, redundancy: bool = False):
    """``(mode index, fraction)`` of a Box action; the argmax over ``masks`` when given.

    With ``redundancy=True`` the action has an 18th entry and the result is
    ``(mode index, fraction, null_motion)``.

    Raises:
        ValueError: for an action that is not a finite array of shape (17,) (or (18,)).
    """
    n = N_MODES + (2 if redundancy else 1)
    a = np.asarray(action, dtype=np.float64) if not isinstance(action, str) else None
    if a is None or a.shape != (n,) or not np.all(np.isfinite(a)):
        extra = ", then null_motion" if redundancy else ""
        raise ValueError(
            f"invalid action {action!r}: expected a finite array of shape ({n},) in "
            f"[-1, 1] (16 mode scores, then the switching fraction{extra})"
        )
    scores = np.clip(a[:N_MODES], -1.0, 1.0)
    if masks is not None:
        scores = np.where(masks, scores, -np.inf)
    mode, frac = int(np.argmax(scores)), (float(np.clip(a[N_MODES], -1, 1)) + 1.0) / 2.0
    if redundancy:
        return mode, frac, float(np.clip(a[N_MODES + 1], -1.0, 1.0))
    return mode, frac


def decode_discrete(action, bins: int, null_levels: tuple[float, ...] | None = None):
    """``(mode index, fraction)`` of a discrete index ``m K + j``.

    With ``null_levels`` (``L`` levels) the index is ``(m K + j) L + l`` and the result is
    ``(mode index, fraction, null_levels[l])``.

    Raises:
        ValueError: for an index that is not an integer in ``[0, 16 K)`` (``[0, 16 K L)``).
    """
    n_levels = 1 if null_levels is None else len(null_levels)
    size = N_MODES * bins * n_levels
    if isinstance(action, np.ndarray) and action.shape == ():
        action = action.item()
    if (
        isinstance(action, (bool, np.bool_))
        or not isinstance(action, (int, np.integer))
        or not 0 <= int(action) < size
    ):
        raise ValueError(f"invalid action {action!r}: expected an integer in Discrete({size})")
    index, level = divmod(int(action), n_levels)
    mode, j = divmod(index, bins)
    if null_levels is None:
        return mode, j / (bins - 1)
    return mode, j / (bins - 1), float(null_levels[level])


def bin_fractions(bins: int) -> list[float]:
    """The switching fractions ``j / (K - 1)`` of ``K`` time bins, largest (longest segment)
    first: the switching times the discrete encoding reaches, as
    :func:`baselines.search.decision_search`'s ``fractions`` take them.

    Raises:
        ValueError: for ``bins`` not an integer >= 2.
    """
    if isinstance(bins, (bool, np.bool_)) or not isinstance(bins, (int, np.integer)) or bins < 2:
        raise ValueError(f"bins must be an integer >= 2, got {bins!r}")
    return [j / (bins - 1) for j in range(bins - 1, -1, -1)]


def encode_discrete(
    mode: int, frac: float, bins: int, null_motion: float = 0.0, null_levels=None
) -> int:
    """The discrete index of ``(mode, frac[, null_motion])``: the inverse of
    :func:`decode_discrete`, ``m K + j`` (``(m K + j) L + l`` with ``null_levels``).

    Raises:
        ValueError: when ``frac`` is not a bin ``j / (K - 1)`` or ``null_motion`` not a level.
    """
    j = int(round(float(frac) * (bins - 1)))
    levels = (0.0,) if null_levels is None else tuple(null_levels)
    if abs(j / (bins - 1) - float(frac)) > 1e-6 or float(null_motion) not in levels:
        raise ValueError(
            f"({mode}, {frac}, {null_motion}) is not on the encoding's {bins} bins and null "
            f"levels {levels}"
        )
    return (int(mode) * bins + j) * len(levels) + levels.index(float(null_motion))


def _check_modes(env: gym.Env) -> None:
    """The encodings cover the 16 mode indices; a ``release=True`` env (80) is native-only."""
    if getattr(env.unwrapped, "release", False):
        raise ValueError(
            "the action encodings cover the 16 mode indices without releases; an env with "
            "release=True (Discrete(80) modes) takes native actions only"
        )


def _hybrid_parts(space: spaces.Space) -> tuple[int, spaces.Box, bool]:
    """``(number of modes, parameter Box, one Box per mode?)`` of a hybrid action space.

    Raises:
        ValueError: for a space that is not ``Tuple(Discrete(n), Box)`` or ``Tuple(Discrete(n),
            Tuple(Box x n))`` with equal one-dimensional finite Boxes and ``n >= 2``.
    """
    ok = (
        isinstance(space, spaces.Tuple)
        and len(space) == 2
        and isinstance(space[0], spaces.Discrete)
        and int(space[0].start) == 0
        and int(space[0].n) >= 2
    )
    per_mode = ok and isinstance(space[1], spaces.Tuple)
    boxes = tuple(space[1]) if per_mode else (space[1],) if ok else ()
    box = boxes[0] if boxes else None
    ok = (
        ok
        and (not per_mode or len(boxes) == int(space[0].n))
        and isinstance(box, spaces.Box)
        and len(box.shape) == 1
        and box.shape[0] >= 1
        and bool(np.all(np.isfinite(box.low)) and np.all(np.isfinite(box.high)))
        and all(b is box or (isinstance(b, spaces.Box) and b == box) for b in boxes)
    )
    if not ok:
        raise ValueError(
            f"not a hybrid action space: {space} (expected Tuple(Discrete(n), Box(d,)) or "
            "Tuple(Discrete(n), Tuple(Box(d,) x n)) with equal finite Boxes)"
        )
    return int(space[0].n), box, per_mode


def hybrid_box(space: spaces.Space) -> spaces.Box:
    """The flat layout of a hybrid action space: ``Box([0, -1 ..], [n - 1, 1 ..], (1 + d,))``.

    Entry 0 is the mode index, entries ``1 .. d`` the chosen mode's parameters scaled to [-1, 1]
    (a parameter's low bound is -1, its high bound 1).

    Args:
        space: ``Tuple(Discrete(n), Box(d,))`` (the native action) or ``Tuple(Discrete(n),
            Tuple(Box(d,) x n))`` (the parameterized encoding).

    Returns:
        The flat ``Box``, float32.

    Raises:
        ValueError: for any other space (see :func:`decode_hybrid`).
    """
    n, box, _ = _hybrid_parts(space)
    d = box.shape[0]
    low = np.array([0.0] + [-1.0] * d, dtype=np.float32)
    high = np.array([n - 1.0] + [1.0] * d, dtype=np.float32)
    return spaces.Box(low, high, dtype=np.float32)


def hybrid_box_dims(box: spaces.Space) -> tuple[int, int]:
    """``(number of modes n, parameters per mode d)`` of a :func:`hybrid_box`.

    Raises:
        ValueError: for a space that is not such a flat layout.
    """
    ok = isinstance(box, spaces.Box) and len(box.shape) == 1 and box.shape[0] >= 2
    n, d = (int(box.high[0]) + 1, box.shape[0] - 1) if ok else (0, 0)
    if ok and n >= 2:
        unit = spaces.Box(-1.0, 1.0, shape=(d,), dtype=np.float32)
        ok = box == hybrid_box(spaces.Tuple((spaces.Discrete(n), unit)))
    if not (ok and n >= 2):
        raise ValueError(
            f"not a flat hybrid layout: {box} (expected Box([0, -1 ..], [n - 1, 1 ..]) of "
            "wag_gym.envs.encodings.hybrid_box)"
        )
    return n, d


def decode_hybrid(action, space: spaces.Space):
    """The element of the hybrid ``space`` that a flat :func:`hybrid_box` action stands for.

    The parameters are clipped to [-1, 1] and mapped linearly onto the Box's bounds; with one
    Box per mode every mode gets the chosen mode's parameters (only the chosen one is read).

    Args:
        action: ``[mode, y_1 .. y_d]`` (the mode a whole number in ``[0, n)``).
        space: The hybrid space (see :func:`hybrid_box`).

    Returns:
        ``(mode, params)`` for ``Tuple(Discrete(n), Box)``, ``(mode, (params,) * n)`` for the
        parameterized space; ``params`` of the Box's dtype.

    Raises:
        ValueError: for an action that is not a finite array of shape ``(1 + d,)`` whose mode
            rounds into ``[0, n)``, or a space that is not hybrid.
    """
    n, box, per_mode = _hybrid_parts(space)
    d = box.shape[0]
    try:
        a = None if isinstance(action, str) else np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        a = None
    ok = a is not None and a.shape == (1 + d,) and bool(np.all(np.isfinite(a)))
    mode = int(np.rint(a[0])) if ok else -1
    if not 0 <= mode < n:
        raise ValueError(
            f"invalid action {action!r}: expected a finite array of shape ({1 + d},): a mode "
            f"index in [0, {n}), then {d} parameter(s) in [-1, 1]"
        )
    y = np.clip(a[1:], -1.0, 1.0)
    params = np.clip(box.low + (y + 1.0) / 2.0 * (box.high - box.low), box.low, box.high)
    params = params.astype(box.dtype)
    return (mode, tuple(params.copy() for _ in range(n))) if per_mode else (mode, params)


class BoxActions(gym.ActionWrapper):
    """``Box(-1, 1, (17,))``: argmax of 16 mode scores, then the switching fraction.

    Args:
        env: A WholeArmGrasp environment (native actions).
        masked_decoding: Take the argmax over the modes allowed by ``action_masks`` only.
    """

    def __init__(self, env: gym.Env, masked_decoding: bool = True):
        _check_modes(env)
        super().__init__(env)
        self.masked_decoding = bool(masked_decoding)
        self.redundancy = bool(getattr(env.unwrapped, "redundancy", False))
        n = N_MODES + (2 if self.redundancy else 1)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float32)

    def action(self, action) -> tuple[int, np.ndarray]:
        """The native action of a Box action (raises ValueError for an invalid one)."""
        masks = self.unwrapped.action_masks() if self.masked_decoding else None
        return native_action_of(*decode_box(action, masks, self.redundancy))


class DiscreteActions(gym.ActionWrapper):
    """``Discrete(16 K)``: mode x switching-time bin, with :meth:`action_masks`.

    Args:
        env: A WholeArmGrasp environment (native actions).
        bins: Number ``K >= 2`` of switching-fraction bins ``j / (K - 1)``.
        null_levels: The ``null_motion`` levels per bin (``redundancy=True`` only; the default
            ``(0.0,)`` keeps ``Discrete(16 K)``).
    """

    def __init__(self, env: gym.Env, bins: int = 5, null_levels=(0.0,)):
        if isinstance(bins, bool) or not isinstance(bins, int) or bins < 2:
            raise ValueError(f"bins must be an integer >= 2, got {bins!r}")
        levels = check_null_levels(null_levels)
        _check_modes(env)
        self.redundancy = bool(getattr(env.unwrapped, "redundancy", False))
        if levels != (0.0,) and not self.redundancy:
            raise ValueError(f"null_levels={null_levels!r} needs an env with redundancy=True")
        super().__init__(env)
        self.bins = bins
        self.null_levels = levels
        self.action_space = spaces.Discrete(N_MODES * bins * len(levels))

    def action(self, action) -> tuple[int, np.ndarray]:
        """The native action of a discrete index (raises ValueError for an invalid one)."""
        if not self.redundancy:
            return native_action_of(*decode_discrete(action, self.bins))
        return native_action_of(*decode_discrete(action, self.bins, self.null_levels))

    def action_masks(self) -> np.ndarray:
        """The native masks repeated for every switching-time bin (and null level), shape
        (16 K L,)."""
        return np.repeat(self.unwrapped.action_masks(), self.bins * len(self.null_levels))


class ParameterizedActions(gym.ActionWrapper):
    """``Tuple(Discrete(16), Tuple(Box(0, 1, (1,)) x 16))``: a mode and a fraction per mode."""

    def __init__(self, env: gym.Env):
        _check_modes(env)
        super().__init__(env)
        self.redundancy = bool(getattr(env.unwrapped, "redundancy", False))
        box = spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32)
        if self.redundancy:  # (fraction, null_motion) per mode
            box = spaces.Box(
                np.array([0.0, -1.0], np.float32),
                np.array([1.0, 1.0], np.float32),
                dtype=np.float32,
            )
        self.action_space = spaces.Tuple((spaces.Discrete(N_MODES), spaces.Tuple((box,) * N_MODES)))

    def action(self, action) -> tuple[int, np.ndarray]:
        """The native action (raises ValueError for an invalid one)."""
        try:
            ok = self.action_space.contains(action)
        except Exception:  # noqa: BLE001 - malformed actions must give the error below
            ok = False
        if not ok:
            raise ValueError(
                f"invalid action {action!r}: expected an element of {self.action_space}"
            )
        mode = int(action[0])
        params = np.asarray(action[1][mode], dtype=float).reshape(-1)
        return native_action_of(mode, *params)


def make_box_env(masked_decoding: bool = True, **kwargs) -> BoxActions:
    """``BoxActions(WholeArmGraspEnv(**kwargs))``: the entry point of the Box ids."""
    return BoxActions(WholeArmGraspEnv(**kwargs), masked_decoding=masked_decoding)


def make_discrete_env(bins: int = 5, null_levels=(0.0,), **kwargs) -> DiscreteActions:
    """``DiscreteActions(WholeArmGraspEnv(**kwargs))``: the entry point of the Discrete ids."""
    if isinstance(bins, bool) or not isinstance(bins, int) or bins < 2:
        raise ValueError(f"bins must be an integer >= 2, got {bins!r}")
    levels = check_null_levels(null_levels)
    if levels != (0.0,) and not kwargs.get("redundancy", False):
        raise ValueError(f"null_levels={null_levels!r} needs redundancy=True")
    return DiscreteActions(WholeArmGraspEnv(**kwargs), bins=bins, null_levels=levels)


def make_parameterized_env(**kwargs) -> ParameterizedActions:
    """``ParameterizedActions(WholeArmGraspEnv(**kwargs))``: the entry point of the Param id."""
    return ParameterizedActions(WholeArmGraspEnv(**kwargs))
