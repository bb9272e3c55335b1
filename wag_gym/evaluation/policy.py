"""The policy interface every baseline and every trained agent implements.

A policy sees the observation and the *unwrapped* environment, i.e. the documented planning
interface: ``env.task``, ``env.grasp``, the state ``env.t``, ``env.theta``, ``env.theta_dot``,
``env.mode``, ``env.action_masks()``, ``env.fraction_for(t_next)``, ``env.min_segment``,
``env.max_decisions``, ``env.torque_limit``, ``env.solver_settings`` and ``env.mask_forces``. It
returns a **native** action ``(mode index, np.array([u]))`` of
:class:`~wag_gym.envs.WholeArmGraspEnv`, whatever encoding it was trained in, so every policy
runs on the same environment through the same harness (:mod:`wag_gym.evaluation.harness`).
"""

from __future__ import annotations

import numpy as np

from wag_gym.modes import ContactMode, action_index, mode_index

__all__ = ["Policy", "NativeAction", "native_action", "null_level"]

NativeAction = tuple[int, np.ndarray]


class Policy:
    """The interface of every baseline and of the trained agents' adapter.

    Attributes:
        name: Short name used in tables.
        n_evaluations: Inverse-problem evaluations (:func:`wag_gym.solve_segment` calls) made by
            the policy in the current episode, or None if it makes none worth reporting.
        planned_cost: The model cost (eq. 31) the policy expects for the episode, or None.
    """

    name: str = "policy"

    def __init__(self) -> None:
        self.n_evaluations: int | None = None
        self.planned_cost: float | None = None

    def reset(self, env) -> None:
        """Prepare an episode; ``env`` is the unwrapped environment just reset.

        Args:
            env: The unwrapped :class:`~wag_gym.envs.WholeArmGraspEnv`.
        """

    def act(self, obs: np.ndarray, env) -> NativeAction:
        """The action at the current decision.

        Args:
            obs: The observation (37 floats).
            env: The unwrapped environment.

        Returns:
            A native action ``(mode index, np.array([u]))``.
        """
        raise NotImplementedError


def native_action(
    env, mode: ContactMode | str, t_next: float, null_motion: float = 0.0
) -> NativeAction:
    """The native action that requests ``mode`` up to the switching time ``t_next``.

    The fraction ``env.fraction_for(t_next)`` is rounded *down* to float32, so the executed time
    is at most one float32 step (~1e-7 s) before the desired one and never crosses the
    final-segment threshold ``t_goal - min_segment`` upward.

    Args:
        env: The unwrapped environment (its current time is the segment's start).
        mode: The requested mode (canonical or the paper's alias); the action's mode index is
            :func:`wag_gym.modes.mode_index` of it, or with ``env.release``
            :func:`wag_gym.modes.action_index` from the env's contacts (a release index when
            ``mode`` drops one of them).
        t_next: Desired next switching time [s]; ``>= t_goal`` means the final segment.
        null_motion: The redundancy parameter in [-1, 1] (used when ``env.redundancy``).

    Returns:
        ``(mode index, np.array([u], float32))``, or ``(mode index, np.array([u, null_motion],
        float32))`` when ``env.redundancy``.

    Raises:
        ValueError: if ``t_next`` is before ``env.t + env.min_segment``, or with
            ``env.release`` if ``mode`` is not reachable from the env's contacts.
    """
    index = action_index(mode, env.contacts) if getattr(env, "release", False) else mode_index(mode)
    u = env.fraction_for(min(float(t_next), env.task.t_goal))
    u32 = np.float32(u)
    if float(u32) > u:
        u32 = np.nextafter(u32, np.float32(0.0))
    if getattr(env, "redundancy", False):
        return index, np.array([u32, null_motion], dtype=np.float32)
    return index, np.array([u32], dtype=np.float32)


def null_level(action: NativeAction) -> float:
    """The redundancy parameter of a native action (0 for an action without one)."""
    params = action[1]
    return float(params[1]) if len(params) > 1 else 0.0
