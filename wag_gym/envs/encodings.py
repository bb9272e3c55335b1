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

The decoders are also plain functions (:func:`decode_box`, :func:`decode_discrete`), which a
trained agent uses to act on the native env whatever id it was trained on. The ``make_*``
factories are the registered ids' entry points.
"""

from __future__ import annotations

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
    "native_action_of",
    "make_box_env",
    "make_discrete_env",
    "make_parameterized_env",
]


def native_action_of(mode: int, frac: float) -> tuple[int, np.ndarray]:
    """The native action ``(mode, np.array([frac]))``, the fraction clipped to [0, 1]."""
    return int(mode), np.array([min(max(float(frac), 0.0), 1.0)])


def decode_box(action, masks: np.ndarray | None = None) -> tuple[int, float]:
    """``(mode index, fraction)`` of a Box action; the argmax over ``masks`` when given.

    Raises:
        ValueError: for an action that is not a finite array of shape (17,).
    """
    a = np.asarray(action, dtype=np.float64) if not isinstance(action, str) else None
    if a is None or a.shape != (N_MODES + 1,) or not np.all(np.isfinite(a)):
        raise ValueError(
            f"invalid action {action!r}: expected a finite array of shape ({N_MODES + 1},) in "
            f"[-1, 1] (16 mode scores, then the switching fraction)"
        )
    scores = np.clip(a[:N_MODES], -1.0, 1.0)
    if masks is not None:
        scores = np.where(masks, scores, -np.inf)
    return int(np.argmax(scores)), (float(np.clip(a[N_MODES], -1, 1)) + 1.0) / 2.0


def decode_discrete(action, bins: int) -> tuple[int, float]:
    """``(mode index, fraction)`` of a discrete index ``m K + j``.

    Raises:
        ValueError: for an index that is not an integer in ``[0, 16 K)``.
    """
    if isinstance(action, np.ndarray) and action.shape == ():
        action = action.item()
    if (
        isinstance(action, (bool, np.bool_))
        or not isinstance(action, (int, np.integer))
        or not 0 <= int(action) < N_MODES * bins
    ):
        raise ValueError(
            f"invalid action {action!r}: expected an integer in Discrete({N_MODES * bins})"
        )
    mode, j = divmod(int(action), bins)
    return mode, j / (bins - 1)


class BoxActions(gym.ActionWrapper):
    """``Box(-1, 1, (17,))``: argmax of 16 mode scores, then the switching fraction.

    Args:
        env: A WholeArmGrasp environment (native actions).
        masked_decoding: Take the argmax over the modes allowed by ``action_masks`` only.
    """

    def __init__(self, env: gym.Env, masked_decoding: bool = True):
        super().__init__(env)
        self.masked_decoding = bool(masked_decoding)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(N_MODES + 1,), dtype=np.float32)

    def action(self, action) -> tuple[int, np.ndarray]:
        """The native action of a Box action (raises ValueError for an invalid one)."""
        masks = self.unwrapped.action_masks() if self.masked_decoding else None
        return native_action_of(*decode_box(action, masks))


class DiscreteActions(gym.ActionWrapper):
    """``Discrete(16 K)``: mode x switching-time bin, with :meth:`action_masks`.

    Args:
        env: A WholeArmGrasp environment (native actions).
        bins: Number ``K >= 2`` of switching-fraction bins ``j / (K - 1)``.
    """

    def __init__(self, env: gym.Env, bins: int = 5):
        if isinstance(bins, bool) or not isinstance(bins, int) or bins < 2:
            raise ValueError(f"bins must be an integer >= 2, got {bins!r}")
        super().__init__(env)
        self.bins = bins
        self.action_space = spaces.Discrete(N_MODES * bins)

    def action(self, action) -> tuple[int, np.ndarray]:
        """The native action of a discrete index (raises ValueError for an invalid one)."""
        return native_action_of(*decode_discrete(action, self.bins))

    def action_masks(self) -> np.ndarray:
        """The native masks repeated for every switching-time bin, shape (16 K,)."""
        return np.repeat(self.unwrapped.action_masks(), self.bins)


class ParameterizedActions(gym.ActionWrapper):
    """``Tuple(Discrete(16), Tuple(Box(0, 1, (1,)) x 16))``: a mode and a fraction per mode."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        box = spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32)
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
        return native_action_of(mode, float(np.asarray(action[1][mode]).reshape(-1)[0]))


def make_box_env(masked_decoding: bool = True, **kwargs) -> BoxActions:
    """``BoxActions(WholeArmGraspEnv(**kwargs))``: the entry point of the Box ids."""
    return BoxActions(WholeArmGraspEnv(**kwargs), masked_decoding=masked_decoding)


def make_discrete_env(bins: int = 5, **kwargs) -> DiscreteActions:
    """``DiscreteActions(WholeArmGraspEnv(**kwargs))``: the entry point of the Discrete ids."""
    if isinstance(bins, bool) or not isinstance(bins, int) or bins < 2:
        raise ValueError(f"bins must be an integer >= 2, got {bins!r}")
    return DiscreteActions(WholeArmGraspEnv(**kwargs), bins=bins)


def make_parameterized_env(**kwargs) -> ParameterizedActions:
    """``ParameterizedActions(WholeArmGraspEnv(**kwargs))``: the entry point of the Param id."""
    return ParameterizedActions(WholeArmGraspEnv(**kwargs))
