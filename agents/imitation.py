"""Behaviour cloning of a maskable policy from demonstrations (supervised pre-training).

Stable-Baselines3 has no imitation learning of its own; its documentation's recipe for
pre-training is a supervised loss on the policy. :func:`behaviour_clone` is that recipe for a
maskable policy (sb3-contrib's ``MaskablePPO`` and the project's ``HybridPPO``): it maximises the
log-likelihood ``policy.evaluate_actions(obs, actions, action_masks)`` of demonstrated actions
under the masks the environment gave there, full batch, with Adam. The model stays an ordinary
SB3 model: it can be saved, evaluated through the harness, or trained on with ``learn``.

Where the demonstrations come from is the caller's business (``experiments.agent_limits`` takes
the exhaustive search's plans over the agent's own action encoding).

    model = MaskablePPO("MlpPolicy", env, seed=0)
    losses = behaviour_clone(model, observations, actions, masks, epochs=1500)
"""

from __future__ import annotations

import numpy as np
import torch as th

__all__ = ["behaviour_clone"]


def behaviour_clone(
    model,
    observations: np.ndarray,
    actions: np.ndarray,
    masks: np.ndarray,
    epochs: int = 1500,
    learning_rate: float = 1e-3,
) -> list[float]:
    """Fit ``model.policy`` to demonstrated actions by maximum likelihood under their masks.

    Args:
        model: A maskable SB3 model (``model.policy.evaluate_actions(obs, actions,
            action_masks=...)``), e.g. ``MaskablePPO``.
        observations: Shape ``(n, *obs_shape)``.
        actions: Shape ``(n,)`` (discrete) or ``(n, action_dim)``.
        masks: The action masks at each observation, shape ``(n, n_mask)``; every demonstrated
            action must be allowed by its mask.
        epochs: Full-batch gradient steps, >= 1.
        learning_rate: Adam's step size, > 0.

    Returns:
        The negative mean log-likelihood before each step.

    Raises:
        ValueError: for empty or misaligned data, a demonstrated action its mask forbids, or a
            bad ``epochs``/``learning_rate``.
    """
    obs = np.asarray(observations, dtype=np.float32)
    act = np.asarray(actions)
    msk = np.asarray(masks, dtype=bool)
    if len(obs) == 0 or not len(obs) == len(act) == len(msk):
        raise ValueError(
            f"demonstrations must be non-empty and aligned, got {len(obs)} observations, "
            f"{len(act)} actions and {len(msk)} masks"
        )
    if isinstance(epochs, bool) or not isinstance(epochs, int) or epochs < 1:
        raise ValueError(f"epochs must be an integer >= 1, got {epochs!r}")
    if not (
        isinstance(learning_rate, (int, float)) and np.isfinite(learning_rate) and learning_rate > 0
    ):
        raise ValueError(f"learning_rate must be a finite number > 0, got {learning_rate!r}")
    if act.ndim == 1:
        bad = np.flatnonzero(~msk[np.arange(len(act)), act.astype(int)])
        if len(bad):
            raise ValueError(
                f"demonstration {int(bad[0])} takes action {int(act[bad[0]])}, which its mask "
                "forbids"
            )
    policy = model.policy
    policy.set_training_mode(True)
    device = policy.device
    obs_t = th.as_tensor(obs, device=device)
    act_t = th.as_tensor(act, device=device)
    msk_t = th.as_tensor(msk, device=device)
    optimizer = th.optim.Adam(policy.parameters(), lr=float(learning_rate))
    losses = []
    for _ in range(epochs):
        _, log_prob, _ = policy.evaluate_actions(obs_t, act_t, action_masks=msk_t)
        loss = -log_prob.mean()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        losses.append(float(loss.detach()))
    policy.set_training_mode(False)
    return losses
