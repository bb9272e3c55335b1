"""HybridPPO: sb3-contrib's MaskablePPO on a hybrid ``Tuple(Discrete, Box)`` action space.

Nothing of PPO is rewritten: rollouts, GAE, the clipped surrogate, the logger, callbacks,
``save``/``load`` and ``predict`` are MaskablePPO's. What changes is where the actions live:

* the env's hybrid space (the native ``Tuple(Discrete(n), Box(d,))`` or the parameterized
  ``Tuple(Discrete(n), Tuple(Box(d,) x n))``) is flattened by :class:`HybridActionVecEnv` into
  :func:`~wag_gym.envs.encodings.hybrid_box` ``[mode, y_1 .. y_d]``, which the rollout buffer
  stores as a ``Box`` and the wrapper decodes back at every step;
* :class:`HybridRolloutBuffer` keeps one mask per mode for that ``Box``;
* the policy is :class:`~agents.hybrid.policy.HybridPolicy` (masked categorical over modes, a
  Gaussian per mode, the continuous log-probability of the chosen mode only).

``predict`` returns the flat action (clipped to its ``Box``, as SB3 does);
``wag_gym.envs.encodings.decode_hybrid(action, env.action_space)`` turns it into the env's
action. Pass ``action_masks=env.action_masks()`` as with MaskablePPO.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from sb3_contrib import MaskablePPO
from sb3_contrib.common.maskable.buffers import MaskableRolloutBuffer
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from agents.hybrid.policy import HybridPolicy
from wag_gym.envs.encodings import decode_hybrid, hybrid_box, hybrid_box_dims

__all__ = ["HybridActionVecEnv", "HybridRolloutBuffer", "HybridPPO"]


class HybridActionVecEnv(VecEnvWrapper):
    """A VecEnv with a hybrid action space seen through its flat layout.

    Args:
        venv: A VecEnv whose action space is hybrid (see
            :func:`~wag_gym.envs.encodings.hybrid_box`).

    Raises:
        ValueError: when it is not.
    """

    def __init__(self, venv: VecEnv):
        self.hybrid_space = venv.action_space
        super().__init__(venv, action_space=hybrid_box(venv.action_space))

    def step_async(self, actions: np.ndarray) -> None:
        """Decode each flat action into the env's hybrid action and step."""
        self.venv.step_async([decode_hybrid(a, self.hybrid_space) for a in actions])

    def step_wait(self):
        return self.venv.step_wait()

    def reset(self):
        return self.venv.reset()


class HybridRolloutBuffer(MaskableRolloutBuffer):
    """MaskableRolloutBuffer for the flat hybrid ``Box``: one mask entry per mode."""

    def reset(self) -> None:
        self.mask_dims = hybrid_box_dims(self.action_space)[0]
        self.action_masks = np.ones((self.buffer_size, self.n_envs, self.mask_dims), np.float32)
        RolloutBuffer.reset(self)


class _FlatHybridActions(OnPolicyAlgorithm):
    """Sits between MaskablePPO and OnPolicyAlgorithm in HybridPPO's MRO: MaskablePPO's
    constructor names the discrete spaces it supports, this lets the flat hybrid ``Box`` in
    (HybridPPO's ``_wrap_env`` has checked the space)."""

    def __init__(self, *args: Any, supported_action_spaces=None, **kwargs: Any):
        super().__init__(*args, supported_action_spaces=(spaces.Box,), **kwargs)


class HybridPPO(MaskablePPO, _FlatHybridActions):
    """MaskablePPO with a hybrid action: a masked mode and the chosen mode's parameters.

    The constructor is MaskablePPO's (same hyperparameters; ``policy_kwargs`` also takes
    ``log_std_init``); ``env`` must have a hybrid action space (or be already wrapped in
    :class:`HybridActionVecEnv`) and ``action_masks()``. See the module docstring.

    Raises:
        ValueError: for an env whose action space is not hybrid.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": HybridPolicy}

    @staticmethod
    def _wrap_env(env: GymEnv, verbose: int = 0, monitor_wrapper: bool = True) -> VecEnv:
        """MaskablePPO's wrapping (Monitor, DummyVecEnv), then :class:`HybridActionVecEnv`."""
        venv = MaskablePPO._wrap_env(env, verbose, monitor_wrapper)
        space = venv.action_space
        try:
            if isinstance(space, spaces.Tuple):
                return HybridActionVecEnv(venv)
            hybrid_box_dims(space)  # already the flat layout
        except ValueError:
            raise ValueError(
                f"HybridPPO needs a hybrid action space, Tuple(Discrete(n), Box(d,)) or "
                f"Tuple(Discrete(n), Tuple(Box(d,) x n)) with equal Boxes, got {space}"
            ) from None
        return venv

    def _setup_model(self) -> None:
        if self.rollout_buffer_class is None:
            self.rollout_buffer_class = HybridRolloutBuffer
        super()._setup_model()
