"""Action encodings of WholeArmGrasp-v0 for Stable-Baselines3 and hybrid-action agents.

SB3 cannot train on ``Tuple``/``Dict`` actions. Each encoding is a subclass of
:class:`~wag_gym.envs.whole_arm_grasp.WholeArmGraspEnv` that only replaces the action space and
decodes its actions into the native ``(mode index, switching fraction)`` (so the Gymnasium
checker sees an unwrapped environment and every id trains by id alone):

* :class:`BoxActionEnv` - ``Box(-1, 1, (17,))``: 16 mode scores decoded by ``argmax`` (over the
  modes :meth:`action_masks` allows, unless ``masked_decoding=False``) and the switching fraction
  ``u = (x + 1) / 2``. Not ``gymnasium.spaces.utils.unflatten``, which decodes a one-hot vector
  by its first non-zero entry. For PPO, SAC, TD3, A2C.
* :class:`DiscreteActionEnv` - ``Discrete(16 K)``: index ``m K + j`` is mode ``m`` with switching
  fraction ``j / (K - 1)`` (``K`` bins, default 5: u in {0, .25, .5, .75, 1}); with
  :meth:`action_masks` for DQN and MaskablePPO (sb3-contrib).
* :class:`ParameterizedActionEnv` - ``Tuple(Discrete(16), Tuple(Box(0, 1, (1,)) x 16))``: a mode
  and one switching fraction per mode, the form P-DQN / MP-DQN agents use.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from wag_gym.envs.whole_arm_grasp import N_MODES, WholeArmGraspEnv

__all__ = ["BoxActionEnv", "DiscreteActionEnv", "ParameterizedActionEnv"]


def _native(mode: int, frac: float) -> tuple[int, float]:
    return int(mode), min(max(float(frac), 0.0), 1.0)


class BoxActionEnv(WholeArmGraspEnv):
    """``Box(-1, 1, (17,))``: argmax of 16 mode scores, then the switching fraction.

    Args:
        masked_decoding: Take the argmax over the modes allowed by ``action_masks`` only.
        **kwargs: Those of :class:`WholeArmGraspEnv`.
    """

    def __init__(self, masked_decoding: bool = True, **kwargs):
        super().__init__(**kwargs)
        self.masked_decoding = bool(masked_decoding)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(N_MODES + 1,), dtype=np.float32)

    def decode(self, action) -> tuple[int, float]:
        """The native action of a Box action (raises ValueError for an invalid one)."""
        a = np.asarray(action, dtype=np.float64) if not isinstance(action, str) else None
        if a is None or a.shape != (N_MODES + 1,) or not np.all(np.isfinite(a)):
            raise ValueError(
                f"invalid action {action!r}: expected a finite array of shape "
                f"({N_MODES + 1},) in {self.action_space}"
            )
        scores = np.clip(a[:N_MODES], -1.0, 1.0)
        if self.masked_decoding:
            scores = np.where(self.action_masks(), scores, -np.inf)
        return _native(int(np.argmax(scores)), (float(np.clip(a[N_MODES], -1, 1)) + 1.0) / 2.0)


class DiscreteActionEnv(WholeArmGraspEnv):
    """``Discrete(16 K)``: mode x switching-time bin, with :meth:`action_masks`.

    Args:
        bins: Number ``K >= 2`` of switching-fraction bins ``j / (K - 1)``.
        **kwargs: Those of :class:`WholeArmGraspEnv`.
    """

    def __init__(self, bins: int = 5, **kwargs):
        if not isinstance(bins, int) or bins < 2:
            raise ValueError(f"bins must be an integer >= 2, got {bins!r}")
        super().__init__(**kwargs)
        self.bins = bins
        self.action_space = spaces.Discrete(N_MODES * bins)

    def decode(self, action) -> tuple[int, float]:
        """The native action of a discrete index (raises ValueError for an invalid one)."""
        if isinstance(action, np.ndarray) and action.shape == ():
            action = action.item()
        if isinstance(action, (bool, np.bool_)) or not self.action_space.contains(action):
            raise ValueError(
                f"invalid action {action!r}: expected an integer in {self.action_space}"
            )
        mode, j = divmod(int(action), self.bins)
        return _native(mode, j / (self.bins - 1))

    def action_masks(self) -> np.ndarray:
        """The native masks repeated for every switching-time bin, shape (16 K,)."""
        return np.repeat(super().action_masks(), self.bins)


class ParameterizedActionEnv(WholeArmGraspEnv):
    """``Tuple(Discrete(16), Tuple(Box(0, 1, (1,)) x 16))``: a mode and a fraction per mode."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        box = spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32)
        self.action_space = spaces.Tuple((spaces.Discrete(N_MODES), spaces.Tuple((box,) * N_MODES)))

    def decode(self, action) -> tuple[int, float]:
        """The native action (raises ValueError for an invalid one)."""
        try:
            ok = self.action_space.contains(action)
        except Exception:  # noqa: BLE001
            ok = False
        if not ok:
            raise ValueError(
                f"invalid action {action!r}: expected an element of {self.action_space}"
            )
        mode = int(action[0])
        return _native(mode, float(np.asarray(action[1][mode]).reshape(-1)[0]))
