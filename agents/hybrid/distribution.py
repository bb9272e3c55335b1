"""The hybrid action distribution: a masked categorical over modes, a Gaussian per mode.

An action is the flat ``[m, x_1 .. x_d]`` of :func:`wag_gym.envs.encodings.hybrid_box`: a mode
``m`` drawn from sb3-contrib's :class:`MaskableCategorical` (masked modes have probability 0),
then that mode's ``d`` parameters from its own diagonal Gaussian ``N(mu_m, sigma_m^2)``. Only
the chosen mode's Gaussian enters the likelihood::

    log p(m, x) = log pi(m) + sum_j log N(x_j; mu_mj, sigma_mj^2)

and the entropy is the joint one, ``H = H(pi) + sum_m pi(m) H(N_m)`` with
``H(N_m) = sum_j (1/2 + log(2 pi)/2 + log sigma_mj)``: a masked mode's Gaussian counts for
nothing. The means depend on the observation; the log standard deviations are parameters, one
per mode and parameter (state-independent, as in SB3's ``DiagGaussianDistribution``).
Parameters are sampled unbounded and clipped to [-1, 1] by the decoder, as SB3's PPO does with a
``Box``; the buffer keeps the unclipped sample whose likelihood was computed.
"""

from __future__ import annotations

import math

import numpy as np
import torch as th
from sb3_contrib.common.maskable.distributions import MaskableCategorical, MaskableDistribution
from torch import nn

__all__ = ["HybridHead", "HybridDistribution"]


class HybridHead(nn.Module):
    """The actor's output layer: mode logits, per-mode means and the per-mode log stds.

    Args:
        latent_dim: Width of the actor's last hidden layer.
        n_modes: Number of modes ``n``.
        param_dim: Parameters per mode ``d``.
        log_std_init: Initial log standard deviation of every parameter.
    """

    def __init__(self, latent_dim: int, n_modes: int, param_dim: int, log_std_init: float):
        super().__init__()
        self.linear = nn.Linear(latent_dim, n_modes * (1 + param_dim))
        self.log_std = nn.Parameter(th.full((n_modes * param_dim,), float(log_std_init)))

    def forward(self, latent: th.Tensor) -> th.Tensor:
        """``[logits (n), means (n d), log stds (n d)]`` per row, shape ``(batch, n (1 + 2 d))``."""
        out = self.linear(latent)
        return th.cat([out, self.log_std.expand(out.shape[0], -1)], dim=1)


class HybridDistribution(MaskableDistribution):
    """A masked categorical over ``n`` modes with a ``d``-dimensional Gaussian per mode.

    Args:
        n_modes: Number of modes ``n >= 2``.
        param_dim: Parameters per mode ``d >= 1``.
        log_std_init: Initial log standard deviation of the parameters.

    Raises:
        ValueError: for ``n < 2`` or ``d < 1``.
    """

    def __init__(self, n_modes: int, param_dim: int, log_std_init: float = 0.0):
        super().__init__()
        if n_modes < 2 or param_dim < 1:
            raise ValueError(
                f"a hybrid distribution needs n_modes >= 2 and param_dim >= 1, got "
                f"n_modes={n_modes!r}, param_dim={param_dim!r}"
            )
        self.n_modes, self.param_dim = int(n_modes), int(param_dim)
        self.log_std_init = float(log_std_init)
        self.categorical: MaskableCategorical | None = None
        self.mean: th.Tensor | None = None  # (batch, n, d)
        self.log_std: th.Tensor | None = None  # (batch, n, d)

    def proba_distribution_net(self, latent_dim: int) -> nn.Module:
        """The :class:`HybridHead` that maps the actor's latent to this distribution's inputs."""
        return HybridHead(latent_dim, self.n_modes, self.param_dim, self.log_std_init)

    def proba_distribution(self, action_logits: th.Tensor) -> HybridDistribution:
        """Set the distribution from a :class:`HybridHead` output (``action_logits``)."""
        n, d = self.n_modes, self.param_dim
        out = action_logits.view(-1, n * (1 + 2 * d))
        logits, mean, log_std = th.split(out, [n, n * d, n * d], dim=1)
        self.categorical = MaskableCategorical(logits=logits)
        self.distribution = self.categorical
        self.mean = mean.reshape(-1, n, d)
        self.log_std = log_std.reshape(-1, n, d)
        return self

    def apply_masking(self, masks: th.Tensor | np.ndarray | None) -> None:
        """Mask modes out (``masks`` of shape ``(batch, n)``, True = allowed; None removes)."""
        self.categorical.apply_masking(masks)

    def _of_modes(self, modes: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """The means and log stds of each row's mode, shape ``(batch, d)`` each."""
        rows = th.arange(modes.shape[0], device=modes.device)
        return self.mean[rows, modes], self.log_std[rows, modes]

    def log_prob(self, actions: th.Tensor) -> th.Tensor:
        """``log pi(m) + log N(x; mu_m, sigma_m)`` of flat actions ``(batch, 1 + d)``."""
        modes = actions[:, 0].round().long()
        mean, log_std = self._of_modes(modes)
        params = actions[:, 1:]
        gauss = -((params - mean) ** 2) / (2 * th.exp(2 * log_std)) - log_std
        gauss = gauss - 0.5 * math.log(2 * math.pi)
        return self.categorical.log_prob(modes) + gauss.sum(dim=1)

    def entropy(self) -> th.Tensor:
        """The joint entropy ``H(pi) + sum_m pi(m) H(N_m)``, shape ``(batch,)``."""
        gauss = (0.5 + 0.5 * math.log(2 * math.pi) + self.log_std).sum(dim=2)
        return self.categorical.entropy() + (self.categorical.probs * gauss).sum(dim=1)

    def _actions(self, modes: th.Tensor, params: th.Tensor) -> th.Tensor:
        return th.cat([modes.unsqueeze(1).to(params.dtype), params], dim=1)

    def sample(self) -> th.Tensor:
        """A mode from the masked categorical, then its parameters from its Gaussian."""
        modes = self.categorical.sample()
        mean, log_std = self._of_modes(modes)
        return self._actions(modes, mean + th.exp(log_std) * th.randn_like(mean))

    def mode(self) -> th.Tensor:
        """The most likely allowed mode and its Gaussian's mean."""
        modes = th.argmax(self.categorical.probs, dim=1)
        return self._actions(modes, self._of_modes(modes)[0])

    def actions_from_params(self, action_logits: th.Tensor, deterministic: bool = False):
        """Actions of the distribution set from ``action_logits``."""
        self.proba_distribution(action_logits)
        return self.get_actions(deterministic=deterministic)

    def log_prob_from_params(self, action_logits: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """Sampled actions and their log-probabilities."""
        actions = self.actions_from_params(action_logits)
        return actions, self.log_prob(actions)
