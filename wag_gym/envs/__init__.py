"""Gymnasium environments and their registration.

======================================  =====================================================
id                                      action space
======================================  =====================================================
``WholeArmGrasp-v0``                    ``Tuple(Discrete(16), Box(0, 1, (1,)))`` (native)
``WholeArmGraspBox-v0``                 ``Box(-1, 1, (17,))`` (PPO, SAC, TD3, A2C)
``WholeArmGraspDiscrete-v0``            ``Discrete(80)`` with ``action_masks`` (DQN, MaskablePPO)
``WholeArmGraspParam-v0``               ``Tuple(Discrete(16), Tuple(Box(1) x 16))`` (P-DQN)
``WholeArmGraspRandom-v0``              native, randomized task family
``WholeArmGraspRandomBox-v0``           Box encoding, randomized task family
``WholeArmGraspRandomDiscrete-v0``      Discrete encoding, randomized task family
======================================  =====================================================

Every id accepts the keyword arguments of :class:`WholeArmGraspEnv` (``physics="model"`` for the
analytic-only variant, ``render_mode``, ...).
"""

from __future__ import annotations

import gymnasium as gym

from wag_gym.envs.whole_arm_grasp import N_MODES, WholeArmGraspEnv, decode_mode, mode_index
from wag_gym.envs.wrappers import BoxActionEnv, DiscreteActionEnv, ParameterizedActionEnv

__all__ = [
    "WholeArmGraspEnv",
    "BoxActionEnv",
    "DiscreteActionEnv",
    "ParameterizedActionEnv",
    "N_MODES",
    "decode_mode",
    "mode_index",
    "ENV_IDS",
]

_IDS = {
    "WholeArmGrasp-v0": ("WholeArmGraspEnv", {}),
    "WholeArmGraspBox-v0": ("BoxActionEnv", {}),
    "WholeArmGraspDiscrete-v0": ("DiscreteActionEnv", {}),
    "WholeArmGraspParam-v0": ("ParameterizedActionEnv", {}),
    "WholeArmGraspRandom-v0": ("WholeArmGraspEnv", {"task_family": "random"}),
    "WholeArmGraspRandomBox-v0": ("BoxActionEnv", {"task_family": "random"}),
    "WholeArmGraspRandomDiscrete-v0": ("DiscreteActionEnv", {"task_family": "random"}),
}
ENV_IDS = tuple(_IDS)

for _id, (_entry, _kwargs) in _IDS.items():
    if _id not in gym.registry:
        gym.register(id=_id, entry_point=f"wag_gym.envs:{_entry}", kwargs=_kwargs)
