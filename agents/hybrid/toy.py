"""A Platform-like toy with a known optimum: each choice has its own best continuous parameter.

:class:`ToyHybridEnv` is one decision. Of the 16 modes of WholeArmGraspEnv's action interface,
the first ``len(rewards)`` are choices; each episode a random non-empty subset of them is
available (the observation and ``action_masks()``). Choice ``k`` at parameter ``x`` in [0, 1]
pays ``rewards[k] - weight * (x - targets[k])**2``, so the optimum is the best available choice
at its own target. The action space is WholeArmGraspEnv's native ``Tuple(Discrete(16), Box(0, 1,
(1,)))``, so the project's own encodings wrap the toy unchanged (``BoxActions(ToyHybridEnv())``
is the argmax Box encoding: one continuous output shared by all choices) and the harness's
:class:`~wag_gym.evaluation.sb3.SB3Policy` decodes any agent on it.

A masked mode is refused with the failure reward ``-1``. :func:`toy_score` measures a policy on
every non-empty subset of choices (the exact expectation over the episodes' draws);
:func:`train_toy` trains HybridPPO on the native action or PPO on the Box encoding with the same
hyperparameters (:data:`TOY_HYPER`), and :func:`score_model` scores either through the harness's
decoding. ``python -m experiments.hybrid_toy`` compares the two.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.env_util import make_vec_env

from agents.hybrid.ppo import HybridPPO
from wag_gym.envs.encodings import BoxActions
from wag_gym.evaluation.sb3 import SB3Policy
from wag_gym.modes import N_MODES

__all__ = [
    "ToyHybridEnv",
    "ToyScore",
    "toy_score",
    "TOY_ENCODINGS",
    "TOY_HYPER",
    "train_toy",
    "score_model",
]

#: The reward of a masked (refused) choice.
FAILURE_REWARD = -1.0


class ToyHybridEnv(gym.Env):
    """One hybrid decision: an available choice and its parameter (see the module docstring).

    Args:
        rewards: The best reward of each choice (at most 16, distinct).
        targets: The best parameter of each choice, in [0, 1].
        weight: The quadratic penalty's weight (> 0).
        tolerance: How far from its target a parameter counts as optimal (``info["optimal"]``).

    Raises:
        ValueError: for mismatched or out-of-range ``rewards`` / ``targets`` or a bad weight.
    """

    metadata: dict = {"render_modes": []}

    def __init__(
        self,
        rewards: Sequence[float] = (1.0, 0.85, 0.7, 0.55),
        targets: Sequence[float] = (0.15, 0.85, 0.4, 0.65),
        weight: float = 8.0,
        tolerance: float = 0.05,
    ):
        self.rewards = np.asarray(rewards, dtype=np.float64)
        self.targets = np.asarray(targets, dtype=np.float64)
        n = self.rewards.size
        if not (
            2 <= n <= N_MODES
            and self.rewards.shape == self.targets.shape == (n,)
            and len(set(self.rewards.tolist())) == n
            and np.all(np.isfinite(self.rewards))
            and np.all((self.targets >= 0.0) & (self.targets <= 1.0))
        ):
            raise ValueError(
                f"rewards and targets must be 2..{N_MODES} distinct finite rewards and as many "
                f"targets in [0, 1], got rewards={rewards!r}, targets={targets!r}"
            )
        if not (np.isfinite(weight) and weight > 0 and np.isfinite(tolerance) and tolerance >= 0):
            raise ValueError(
                f"weight must be > 0 and tolerance >= 0, got {weight!r}, {tolerance!r}"
            )
        self.n_choices, self.weight, self.tolerance = n, float(weight), float(tolerance)
        self.action_space = spaces.Tuple(
            (spaces.Discrete(N_MODES), spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32))
        )
        self.observation_space = spaces.Box(0.0, 1.0, shape=(N_MODES,), dtype=np.float32)
        self._available = np.zeros(N_MODES, dtype=bool)

    def action_masks(self) -> np.ndarray:
        """The available choices, shape (16,)."""
        return self._available.copy()

    def optimum(self) -> tuple[int, float, float]:
        """``(choice, parameter, reward)`` of the best action now."""
        k = int(np.argmax(np.where(self._available[: self.n_choices], self.rewards, -np.inf)))
        return k, float(self.targets[k]), float(self.rewards[k])

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """A new draw; ``options={"available": [k, ...]}`` sets the available choices.

        Raises:
            ValueError: for an empty set or a choice that is not in ``range(n_choices)``.
        """
        super().reset(seed=seed)
        chosen = (options or {}).get("available")
        if chosen is None:
            draw = self.np_random.random(self.n_choices) < 0.5
            while not draw.any():
                draw = self.np_random.random(self.n_choices) < 0.5
            chosen = np.flatnonzero(draw)
        chosen = [int(k) for k in chosen]
        if not chosen or not all(0 <= k < self.n_choices for k in chosen):
            raise ValueError(
                f"available must be a non-empty set of choices in [0, {self.n_choices}), "
                f"got {options.get('available')!r}"
            )
        self._available[:] = False
        self._available[chosen] = True
        return self._available.astype(np.float32), {}

    def step(self, action):
        """Pay for ``(choice, np.array([x]))``; the episode ends.

        Raises:
            ValueError: for an action outside the action space.
        """
        try:
            ok = self.action_space.contains((int(action[0]), np.asarray(action[1], np.float32)))
        except (TypeError, ValueError, IndexError):
            ok = False
        if not ok:
            raise ValueError(
                f"invalid action {action!r}: expected an element of {self.action_space}"
            )
        k, x = int(action[0]), float(np.asarray(action[1]).reshape(-1)[0])
        best, target, top = self.optimum()
        if self._available[k]:
            reward = float(self.rewards[k] - self.weight * (x - self.targets[k]) ** 2)
        else:
            reward = FAILURE_REWARD
        info = {
            "choice": k,
            "x": x,
            "regret": top - reward,
            "optimal": k == best and abs(x - target) <= self.tolerance,
            "is_success": bool(self._available[k]),
        }
        return self._available.astype(np.float32), reward, True, False, info


@dataclass(frozen=True)
class ToyScore:
    """A policy on every non-empty subset of the toy's choices.

    Attributes:
        optimal_rate: Fraction of subsets on which it takes the best choice within tolerance.
        right_choice_rate: Fraction on which it takes the best choice.
        mean_regret: Mean of optimal reward minus its reward.
        max_param_error: Largest ``|x - target|`` among the subsets with the right choice.
    """

    optimal_rate: float
    right_choice_rate: float
    mean_regret: float
    max_param_error: float


def toy_score(act: Callable[[np.ndarray, ToyHybridEnv], tuple], env: ToyHybridEnv) -> ToyScore:
    """Score a policy on every non-empty subset of the toy's choices.

    Args:
        act: ``act(obs, env) -> native action`` (e.g. ``SB3Policy(model).act``).
        env: The toy (unwrapped).
    """
    subsets: Iterable = itertools.chain.from_iterable(
        itertools.combinations(range(env.n_choices), r) for r in range(1, env.n_choices + 1)
    )
    optimal, right, regret, errors = [], [], [], [0.0]
    for subset in subsets:
        obs, _ = env.reset(options={"available": subset})
        best, target, _ = env.optimum()
        *_, info = env.step(act(obs, env))
        optimal.append(info["optimal"])
        right.append(info["choice"] == best)
        regret.append(info["regret"])
        if info["choice"] == best:
            errors.append(abs(info["x"] - target))
    return ToyScore(
        optimal_rate=float(np.mean(optimal)),
        right_choice_rate=float(np.mean(right)),
        mean_regret=float(np.mean(regret)),
        max_param_error=float(max(errors)),
    )


#: The agents compared on the toy: HybridPPO on its native action, PPO on the argmax Box.
TOY_ENCODINGS = ("hybrid", "box")
#: The hyperparameters of both agents on the toy (the same for the two; ``log_std_init`` in the
#: units of the [-1, 1] outputs of both). One-step episodes: no discount, Monte-Carlo returns.
TOY_HYPER: dict = {
    "n_steps": 128,
    "batch_size": 64,
    "n_epochs": 10,
    "learning_rate": 1e-3,
    "gamma": 1.0,
    "gae_lambda": 1.0,
    "ent_coef": 0.0,
    "policy_kwargs": {"net_arch": [64, 64], "log_std_init": -1.0},
}


def train_toy(encoding: str, steps: int, seed: int, n_envs: int = 2, **hyper) -> BaseAlgorithm:
    """Train an agent on the toy (single-threaded, seeded: the same call gives the same model).

    Args:
        encoding: ``"hybrid"`` (HybridPPO on the native action) or ``"box"`` (PPO on
            ``BoxActions(toy)``: 16 scores decoded by a masked argmax and one shared parameter).
        steps: Environment steps.
        seed: Seeds the model and environment ``i`` with ``seed + i``.
        n_envs: Vectorised environments (DummyVecEnv).
        **hyper: Overrides of :data:`TOY_HYPER` (a ``policy_kwargs`` replaces it whole).

    Raises:
        ValueError: for an unknown encoding.
    """
    if encoding not in TOY_ENCODINGS:
        raise ValueError(f"encoding must be one of {TOY_ENCODINGS}, got {encoding!r}")
    torch.set_num_threads(1)
    make = ToyHybridEnv if encoding == "hybrid" else (lambda: BoxActions(ToyHybridEnv()))
    cls = HybridPPO if encoding == "hybrid" else PPO
    venv = make_vec_env(make, n_envs=n_envs, seed=seed)
    kwargs = {**TOY_HYPER, **hyper}
    kwargs["policy_kwargs"] = dict(kwargs["policy_kwargs"])
    return cls("MlpPolicy", venv, seed=seed, device="cpu", **kwargs).learn(steps)


def score_model(model: BaseAlgorithm, env: ToyHybridEnv | None = None) -> ToyScore:
    """:func:`toy_score` of a trained model acting deterministically through
    :class:`~wag_gym.evaluation.sb3.SB3Policy` (which decodes its encoding)."""
    return toy_score(SB3Policy(model).act, env or ToyHybridEnv())
