"""A critic of an agent's decisions, learned from the branches of a search: which segments fail.

Behaviour cloning (:mod:`agents.imitation`) teaches a policy the one action a search chose at
each state of its plan. The search solved many more segments than it kept: at every decision
state it expanded, it tried the children of that state, and the model refused most of them
(a contact past a link end, a friction pyramid left, an infeasible QP, a missed goal). Each of
those verdicts is a label the chosen plan does not carry. :class:`SegmentCritic` learns them:
a network of the observation that gives, for every action of the discrete encoding, the
probability that the model refuses the segment the action starts (``failure_code != 0`` of the
step). :class:`CriticFilter` puts an agent's actions that the critic expects to fail behind
those it expects to be feasible, in the agent's own order within each group, so that the agent
alone avoids the refusals it learned nothing about, and a search it guides
(:class:`baselines.policies.GuidedPolicy`) tries the feasible children first.

The data come from :func:`baselines.search.decision_search` (its ``on_children`` hook);
``experiments/segment_critic.py`` collects them on the tier's train split and the wide family's
draws, trains the critic and measures it.

    critic, losses = fit_critic(observations, state_index, actions, failed, n_actions=240)
    agent = CriticFilter(load_agent("runs/clone_agent/seed_0"), critic)
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch as th

from wag_gym.modes import N_MODES

__all__ = ["SegmentCritic", "fit_critic", "CriticFilter", "load_critic"]

#: The file names of a saved critic (:meth:`SegmentCritic.save`).
WEIGHTS, META = "critic.pt", "critic.json"


class SegmentCritic:
    """P(the model refuses the segment an action starts), for every action of a discrete
    encoding, from the observation.

    An MLP (``tanh``, the sizes of ``net_arch``) of the observation standardised by the training
    data's mean and standard deviation, with one logit per action.

    Args:
        n_obs: Length of the observation.
        n_actions: Actions of the discrete encoding (``Discrete(n)``).
        net_arch: Hidden layer sizes.
        obs_mean: Mean of the training observations (None: zeros).
        obs_std: Their standard deviation (None: ones; entries below 1e-6 are taken as 1).
        seed: Seed of the initial weights.
    """

    def __init__(
        self,
        n_obs: int,
        n_actions: int,
        net_arch: Sequence[int] = (128, 128),
        obs_mean: np.ndarray | None = None,
        obs_std: np.ndarray | None = None,
        seed: int = 0,
    ) -> None:
        for key, value in (("n_obs", n_obs), ("n_actions", n_actions)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"{key} must be an integer >= 1, got {value!r}")
        arch = list(net_arch)
        if not arch or any(isinstance(h, bool) or not isinstance(h, int) or h < 1 for h in arch):
            raise ValueError(f"net_arch must list layer sizes >= 1, got {net_arch!r}")
        self.n_obs, self.n_actions, self.net_arch = int(n_obs), int(n_actions), arch
        mean = np.zeros(n_obs) if obs_mean is None else np.asarray(obs_mean, dtype=float)
        std = np.ones(n_obs) if obs_std is None else np.asarray(obs_std, dtype=float)
        if mean.shape != (n_obs,) or std.shape != (n_obs,):
            raise ValueError(
                f"obs_mean and obs_std must have shape ({n_obs},), got {mean.shape} and {std.shape}"
            )
        self.obs_mean = mean.astype(np.float32)
        self.obs_std = np.where(std < 1e-6, 1.0, std).astype(np.float32)
        self.info: dict = {}
        with th.random.fork_rng():
            th.manual_seed(int(seed))
            layers: list[th.nn.Module] = []
            width = self.n_obs
            for h in arch:
                layers += [th.nn.Linear(width, h), th.nn.Tanh()]
                width = h
            layers.append(th.nn.Linear(width, self.n_actions))
            self.net = th.nn.Sequential(*layers)
        self.net.eval()

    def logits(self, obs: np.ndarray) -> th.Tensor:
        """The failure logits of a batch of observations ``(n, n_obs)`` (a tensor, with grad)."""
        x = (np.asarray(obs, dtype=np.float32) - self.obs_mean) / self.obs_std
        return self.net(th.as_tensor(x))

    def fail_probs(self, obs: np.ndarray) -> np.ndarray:
        """P(refused) of every action at one observation, shape ``(n_actions,)``.

        Raises:
            ValueError: for an observation of the wrong length or with non-finite entries.
        """
        x = np.asarray(obs, dtype=np.float32).reshape(-1)
        if x.shape != (self.n_obs,) or not np.all(np.isfinite(x)):
            raise ValueError(
                f"the critic takes a finite observation of length {self.n_obs}, got shape "
                f"{np.shape(obs)}"
            )
        with th.no_grad():
            return th.sigmoid(self.logits(x[None])[0]).numpy().astype(float)

    def save(self, out: str | Path, info: dict | None = None) -> Path:
        """Write ``critic.pt`` (weights) and ``critic.json`` (sizes, standardisation, ``info``)
        into the directory ``out``; returns it."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        th.save(self.net.state_dict(), out / WEIGHTS)
        meta = {
            "n_obs": self.n_obs,
            "n_actions": self.n_actions,
            "net_arch": self.net_arch,
            "obs_mean": self.obs_mean.tolist(),
            "obs_std": self.obs_std.tolist(),
            "info": info or {},
        }
        (out / META).write_text(json.dumps(meta, indent=1) + "\n")
        return out


def load_critic(run: str | Path) -> SegmentCritic:
    """A critic saved by :meth:`SegmentCritic.save`.

    Raises:
        ValueError: when ``run`` lacks ``critic.pt`` or ``critic.json``.
    """
    run = Path(run)
    if not (run / WEIGHTS).is_file() or not (run / META).is_file():
        raise ValueError(
            f"{str(run)!r} is not a saved critic: expected {WEIGHTS} and {META} in it "
            "(the output of python -m experiments.segment_critic)"
        )
    meta = json.loads((run / META).read_text())
    critic = SegmentCritic(
        meta["n_obs"], meta["n_actions"], meta["net_arch"], meta["obs_mean"], meta["obs_std"]
    )
    critic.net.load_state_dict(th.load(run / WEIGHTS, weights_only=True))
    critic.info = meta.get("info", {})
    return critic


def fit_critic(
    observations: np.ndarray,
    state_index: np.ndarray,
    actions: np.ndarray,
    failed: np.ndarray,
    n_actions: int,
    net_arch: Sequence[int] = (128, 128),
    epochs: int = 30,
    batch_size: int = 4096,
    learning_rate: float = 1e-3,
    seed: int = 0,
) -> tuple[SegmentCritic, list[float]]:
    """Fit a :class:`SegmentCritic` to a search's verdicts by binary cross-entropy.

    A sample is one solved child: the observation of its decision state, its action and
    whether the model refused its segment. Only the logit of the sample's action is fitted;
    the other actions of a state are what its other samples say.

    Args:
        observations: The decision states' observations, shape ``(n_states, n_obs)``.
        state_index: Per sample, its state's row of ``observations``, shape ``(n,)``.
        actions: Per sample, its action of the discrete encoding, shape ``(n,)``.
        failed: Per sample, True when the model refused the segment, shape ``(n,)``.
        n_actions: Actions of the encoding.
        net_arch: Hidden layer sizes.
        epochs: Passes over the samples (shuffled), >= 1.
        batch_size: Samples per Adam step, >= 1.
        learning_rate: Adam's step size, > 0.
        seed: Seed of the weights and of the shuffling.

    Returns:
        The critic and the mean loss of each epoch.

    Raises:
        ValueError: for empty or misaligned data, an index or action out of range, or a bad
            ``epochs``/``batch_size``/``learning_rate``.
    """
    obs = np.asarray(observations, dtype=np.float32)
    idx, act = np.asarray(state_index), np.asarray(actions)
    y = np.asarray(failed, dtype=np.float32)
    if obs.ndim != 2 or len(obs) == 0 or len(idx) == 0 or not len(idx) == len(act) == len(y):
        raise ValueError(
            f"the data must be non-empty and aligned: observations of shape (n_states, n_obs) "
            f"and as many state indices, actions and labels; got observations {obs.shape}, "
            f"{len(idx)} indices, {len(act)} actions, {len(y)} labels"
        )
    if idx.min() < 0 or idx.max() >= len(obs):
        raise ValueError(f"state_index must lie in [0, {len(obs)}), got {idx.min()}..{idx.max()}")
    if act.min() < 0 or act.max() >= n_actions:
        raise ValueError(f"actions must lie in [0, {n_actions}), got {act.min()}..{act.max()}")
    for key, value in (("epochs", epochs), ("batch_size", batch_size)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{key} must be an integer >= 1, got {value!r}")
    if not (isinstance(learning_rate, (int, float)) and np.isfinite(learning_rate)
            and learning_rate > 0):  # fmt: skip
        raise ValueError(f"learning_rate must be a finite number > 0, got {learning_rate!r}")
    critic = SegmentCritic(
        obs.shape[1], n_actions, net_arch, obs.mean(axis=0), obs.std(axis=0), seed=seed
    )
    x = th.as_tensor((obs - critic.obs_mean) / critic.obs_std)
    idx_t, act_t, y_t = th.as_tensor(idx, dtype=th.long), th.as_tensor(act), th.as_tensor(y)
    rng = np.random.default_rng(seed)
    optimizer = th.optim.Adam(critic.net.parameters(), lr=float(learning_rate))
    loss_fn = th.nn.BCEWithLogitsLoss()
    critic.net.train()
    losses = []
    for _ in range(epochs):
        order = th.as_tensor(rng.permutation(len(idx)))
        total = 0.0
        for start in range(0, len(order), batch_size):
            b = order[start : start + batch_size]
            logits = critic.net(x[idx_t[b]]).gather(1, act_t[b, None].long())[:, 0]
            loss = loss_fn(logits, y_t[b])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += float(loss.detach()) * len(b)
        losses.append(total / len(order))
    critic.net.eval()
    return critic, losses


class CriticFilter:
    """An agent whose actions the critic expects the model to refuse come last.

    The allowed actions are ranked in two groups, each in the agent's order (its masked
    probabilities, ties in index order): first those whose failure probability is below
    ``threshold``, then the others. The agent acts by the first; a
    :class:`baselines.policies.GuidedPolicy` searches them in this order. With ``within``, only
    the agent's ``within`` most probable actions are reordered so, and the rest follow in the
    agent's order: a beam of that width (``top_k``) keeps the agent's set of actions and tries
    the ones the critic trusts first.

    Args:
        agent: A deterministic discrete maskable agent with ``encoding_masks``,
            ``action_probs`` and ``rank`` (:class:`~wag_gym.evaluation.sb3.SB3Policy` or
            :class:`~wag_gym.evaluation.sb3.AgentEnsemble`).
        critic: A :class:`SegmentCritic` of the agent's encoding.
        threshold: The failure probability from which an action is put back, in (0, 1].
        within: Reorder only the agent's this many most probable actions (None: all), >= 1.
        name: Name in tables (default: the agent's with ``" + critic"``).

    Raises:
        ValueError: for an agent that cannot rank its actions, a critic of another number of
            actions, a threshold outside (0, 1] or a ``within`` below 1.
    """

    def __init__(self, agent, critic: SegmentCritic, threshold: float = 0.5,
                 within: int | None = None, name: str | None = None) -> None:  # fmt: skip
        if not getattr(agent, "rankable", False):
            raise ValueError(
                f"CriticFilter needs a deterministic MaskablePPO of the discrete encoding (or an "
                f"ensemble of them), got {getattr(agent, 'name', type(agent).__name__)!r}"
            )
        n_actions = _n_actions(agent)
        if critic.n_actions != n_actions:
            raise ValueError(
                f"the critic rates {critic.n_actions} actions, the agent's encoding has {n_actions}"
            )
        if not (isinstance(threshold, (int, float)) and not isinstance(threshold, bool)
                and 0.0 < threshold <= 1.0):  # fmt: skip
            raise ValueError(f"threshold must be a probability in (0, 1], got {threshold!r}")
        if within is not None and (isinstance(within, bool) or not isinstance(within, int)
                                   or within < 1):  # fmt: skip
            raise ValueError(f"within must be None or an integer >= 1, got {within!r}")
        self.agent, self.critic, self.threshold = agent, critic, float(threshold)
        self.within = within
        more = "" if within is None else f" (within top {within})"
        self.name = name or f"{getattr(agent, 'name', 'agent')} + critic{more}"
        self.n_evaluations: int | None = None
        self.planned_cost: float | None = None

    def reset(self, env) -> None:
        self.agent.reset(env)

    def action_ranking(self, obs: np.ndarray, env) -> list:
        """The allowed actions, those the critic expects to be feasible first, each group in
        the agent's order, as native actions."""
        masks = self.agent.encoding_masks(env)
        probs = self.agent.action_probs(obs, masks)
        allowed = int(masks.sum())
        head = np.zeros(len(probs), dtype=bool)  # the actions reordered: the agent's first ones
        head[np.argsort(-probs, kind="stable")[: min(self.within or allowed, allowed)]] = True
        trusted = head & (self.critic.fail_probs(obs) < self.threshold)
        if not trusted.any():  # the critic doubts them all: the agent's own order
            trusted = head
        # a rank over the allowed actions: the trusted ones, the rest of the head, the others
        score = np.where(masks, probs + 2.0 * head + 2.0 * trusted, -1.0)
        return self.agent.rank(score, masks)

    def act(self, obs: np.ndarray, env):
        """The agent's most probable allowed action the critic expects to be feasible (its most
        probable one when it doubts them all)."""
        return self.action_ranking(obs, env)[0]


def _n_actions(agent) -> int:
    """The number of actions of a discrete agent's encoding."""
    return N_MODES * agent.bins * (len(agent.null_levels or ()) or 1)
