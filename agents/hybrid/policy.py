"""HybridPolicy: sb3-contrib's maskable actor-critic with the hybrid distribution as its head."""

from __future__ import annotations

from typing import Any

from gymnasium import spaces
from sb3_contrib.common.maskable.policies import MaskableActorCriticPolicy
from stable_baselines3.common.type_aliases import Schedule

from agents.hybrid.distribution import HybridDistribution
from wag_gym.envs.encodings import hybrid_box_dims

__all__ = ["HybridPolicy"]


class HybridPolicy(MaskableActorCriticPolicy):
    """:class:`MaskableActorCriticPolicy` (features, MLP, value head, optimizer, ``predict``,
    ``evaluate_actions`` with masks) whose action head is a
    :class:`~agents.hybrid.distribution.HybridDistribution`.

    Args:
        observation_space: The observation space.
        action_space: The flat hybrid layout (:func:`wag_gym.envs.encodings.hybrid_box`).
        lr_schedule: The learning-rate schedule.
        log_std_init: Initial log standard deviation of the continuous parameters.
        **kwargs: The arguments of :class:`MaskableActorCriticPolicy` (``net_arch``, ...).

    Raises:
        ValueError: when ``action_space`` is not a flat hybrid layout.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Schedule,
        log_std_init: float = 0.0,
        **kwargs: Any,
    ):
        n_modes, param_dim = hybrid_box_dims(action_space)
        # Set before nn.Module.__init__ (a plain attribute): _build reads it. The parent builds
        # its distribution from the action space and knows only discrete ones, so it is given
        # the mode part; the flat Box is restored right after.
        self._hybrid_dist = HybridDistribution(n_modes, param_dim, log_std_init)
        super().__init__(observation_space, spaces.Discrete(n_modes), lr_schedule, **kwargs)
        self.action_space = action_space

    def _build(self, lr_schedule: Schedule) -> None:
        """The parent's networks and optimizer, with the hybrid head as ``action_net``."""
        self.action_dist = self._hybrid_dist
        super()._build(lr_schedule)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data["log_std_init"] = self._hybrid_dist.log_std_init
        return data
