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
``WholeArmGraspDexterous-v0``           native ``Tuple(Discrete(16), Box([0, -1], [1, 1]))``
``WholeArmGraspDexterousBox-v0``        ``Box(-1, 1, (18,))``
``WholeArmGraspDexterousDiscrete-v0``   ``Discrete(240)`` (mode x 5 bins x null levels -1/0/1)
``WholeArmGraspDexterousParam-v0``      ``Tuple(Discrete(16), Tuple(Box([0, -1], [1, 1]) x 16))``
``WholeArmGraspMismatch-v0``            native, closed loop under model-plant mismatch
``WholeArmGraspMismatchBox-v0``         Box encoding, closed loop under mismatch
``WholeArmGraspMismatchDiscrete-v0``    Discrete encoding, closed loop under mismatch
``WholeArmGraspMismatchParam-v0``       Param encoding, closed loop under mismatch
``WholeArmGraspDexterousMismatch*-v0``  the four dexterous ids, closed loop under mismatch
======================================  =====================================================

The four ``Dexterous`` ids are the **dexterous tier**
(:func:`wag_gym.envs.task_family.dexterous_task`): wide-family tasks that no rolling-only plan
solves from any grasp tried, plus at most a third of rolling-solvable ones for contrast, each
from the grasp the tier names. They switch on the decisions that solve it
(``event_rule="decide"``: a touch ends the segment and the next decision picks the new contact
set's mode; ``redundancy=True``: the null-space parameter); a reset draws a task of the tier's
``train`` split, and ``reset(options={"task_seed": i})`` selects task ``i`` (the benchmark's
``held_out`` split is never drawn).

The ``Mismatch`` ids run the **closed loop under model-plant mismatch**
(``feedback="closed"``: every decision starts from PyBullet's measured state;
``mismatch=True``: every reset draws a plant, from ``reset(seed=...)``, that differs from the
model the inverse problem and the planners use; :mod:`wag_gym.envs.mismatch`). They are the
ids to train agents that act on what happened (``physics="model"`` makes them the model again:
the world is then the model and the draw does nothing).

Every id accepts the keyword arguments of :class:`WholeArmGraspEnv` (``physics="model"`` for the
analytic-only variant, ``render_mode``, ...); the encoded ids are the native env inside an
action wrapper of :mod:`wag_gym.envs.encodings` (``bins`` for Discrete, ``masked_decoding`` for
Box), so ``env.unwrapped`` is always the native :class:`WholeArmGraspEnv`.
"""

from __future__ import annotations

import importlib

import gymnasium as gym

#: Public names and their modules, loaded on first use (registering the ids imports nothing).
_EXPORTS = {
    "WholeArmGraspEnv": "wag_gym.envs.whole_arm_grasp",
    "BoxActions": "wag_gym.envs.encodings",
    "DiscreteActions": "wag_gym.envs.encodings",
    "ParameterizedActions": "wag_gym.envs.encodings",
    "decode_box": "wag_gym.envs.encodings",
    "decode_discrete": "wag_gym.envs.encodings",
}

__all__ = [
    "WholeArmGraspEnv",
    "BoxActions",
    "DiscreteActions",
    "ParameterizedActions",
    "decode_box",
    "decode_discrete",
    "ENV_IDS",
]

_ENTRY = {
    "native": "wag_gym.envs.whole_arm_grasp:WholeArmGraspEnv",
    "box": "wag_gym.envs.encodings:make_box_env",
    "discrete": "wag_gym.envs.encodings:make_discrete_env",
    "param": "wag_gym.envs.encodings:make_parameterized_env",
}
_DEXTEROUS = {
    "task_family": "dexterous",
    "event_rule": "decide",
    "redundancy": True,
}
_MISMATCH = {"feedback": "closed", "mismatch": True}
_IDS = {
    "WholeArmGrasp-v0": ("native", {}),
    "WholeArmGraspBox-v0": ("box", {}),
    "WholeArmGraspDiscrete-v0": ("discrete", {}),
    "WholeArmGraspParam-v0": ("param", {}),
    "WholeArmGraspRandom-v0": ("native", {"task_family": "random"}),
    "WholeArmGraspRandomBox-v0": ("box", {"task_family": "random"}),
    "WholeArmGraspRandomDiscrete-v0": ("discrete", {"task_family": "random"}),
    # the dexterous tier (see the module docstring): the contact-mode decisions on
    "WholeArmGraspDexterous-v0": ("native", _DEXTEROUS),
    "WholeArmGraspDexterousBox-v0": ("box", _DEXTEROUS),
    "WholeArmGraspDexterousDiscrete-v0": (
        "discrete",
        {**_DEXTEROUS, "null_levels": (-1.0, 0.0, 1.0)},
    ),
    "WholeArmGraspDexterousParam-v0": ("param", _DEXTEROUS),
    # the closed loop on PyBullet's measured state under model-plant mismatch
    "WholeArmGraspMismatch-v0": ("native", _MISMATCH),
    "WholeArmGraspMismatchBox-v0": ("box", _MISMATCH),
    "WholeArmGraspMismatchDiscrete-v0": ("discrete", _MISMATCH),
    "WholeArmGraspMismatchParam-v0": ("param", _MISMATCH),
    "WholeArmGraspDexterousMismatch-v0": ("native", {**_DEXTEROUS, **_MISMATCH}),
    "WholeArmGraspDexterousMismatchBox-v0": ("box", {**_DEXTEROUS, **_MISMATCH}),
    "WholeArmGraspDexterousMismatchDiscrete-v0": (
        "discrete",
        {**_DEXTEROUS, **_MISMATCH, "null_levels": (-1.0, 0.0, 1.0)},
    ),
    "WholeArmGraspDexterousMismatchParam-v0": ("param", {**_DEXTEROUS, **_MISMATCH}),
}
ENV_IDS = tuple(_IDS)

for _id, (_encoding, _kwargs) in _IDS.items():
    if _id not in gym.registry:
        gym.register(id=_id, entry_point=_ENTRY[_encoding], kwargs=_kwargs)


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'wag_gym.envs' has no attribute {name!r}")
