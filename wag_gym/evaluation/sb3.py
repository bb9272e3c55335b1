"""Trained Stable-Baselines3 / sb3-contrib agents: the algorithms, the run format, the policy.

* :data:`ALGOS` - the algorithms the project trains and the action encoding each fits; an
  algorithm defined on a floor above (the agents' own ``hybrid_ppo``) enters it with
  :func:`register_algo` when its package is imported, so that this floor never imports it;
* the **run format** of ``python -m agents.train``: a directory with ``model.zip`` (and
  ``vecnormalize.pkl``, ``replay_buffer.pkl`` when present), ``config.yaml`` (the exact resolved
  config: ``algo``, ``env_id``, ...), ``versions.json``; :func:`save_run` writes it,
  :func:`load_agent` reads it back as a harness policy;
* :class:`SB3Policy` - a model as a :class:`~wag_gym.evaluation.policy.Policy` on the native
  environment; :class:`AgentEnsemble` - several of them as one (their mean probabilities).

torch and SB3 are imported only when a model is built or loaded (``pip install wag_gym[agents]``),
so the environment and the baselines work without them.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import inspect
import json
import pickle
import platform
import re
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from wag_gym.evaluation.config import UsageError
from wag_gym.modes import N_MODES

__all__ = [
    "ALGOS",
    "AlgoSpec",
    "BOX_IDS",
    "DISCRETE_IDS",
    "PARAM_IDS",
    "HYBRID_IDS",
    "register_algo",
    "get_algo",
    "canonical_id",
    "SB3Policy",
    "AgentEnsemble",
    "StackedActors",
    "load_ensemble",
    "sibling_path",
    "write_run_info",
    "save_run",
    "load_model",
    "load_agent",
    "read_run_config",
    "versions",
]

# The mismatch ids train in PyBullet (the model never sees the plant draw): their sections of
# agents/configs/*.yaml set physics="pybullet" for training and evaluation.
BOX_IDS = (
    "WholeArmGraspBox-v0",
    "WholeArmGraspRandomBox-v0",
    "WholeArmGraspDexterousBox-v0",
    "WholeArmGraspMismatchBox-v0",
    "WholeArmGraspDexterousMismatchBox-v0",
)
DISCRETE_IDS = (
    "WholeArmGraspDiscrete-v0",
    "WholeArmGraspRandomDiscrete-v0",
    "WholeArmGraspDexterousDiscrete-v0",
    "WholeArmGraspMismatchDiscrete-v0",
    "WholeArmGraspDexterousMismatchDiscrete-v0",
)
#: The parameterized encoding's ids (one Box of parameters per mode).
PARAM_IDS = (
    "WholeArmGraspParam-v0",
    "WholeArmGraspDexterousParam-v0",
    "WholeArmGraspMismatchParam-v0",
    "WholeArmGraspDexterousMismatchParam-v0",
)
#: The ids with a hybrid action space: the parameterized encoding and the native ``Tuple``.
HYBRID_IDS = (
    *PARAM_IDS,
    "WholeArmGrasp-v0",
    "WholeArmGraspRandom-v0",
    "WholeArmGraspDexterous-v0",
    "WholeArmGraspMismatch-v0",
    "WholeArmGraspDexterousMismatch-v0",
)


@dataclass(frozen=True)
class AlgoSpec:
    """An algorithm of the training CLI.

    Attributes:
        name: The CLI name.
        module: The module of its class.
        class_name: The Stable-Baselines3 / sb3-contrib class.
        env_ids: The environment ids whose action space the algorithm fits.
        off_policy: Whether it has a replay buffer.
    """

    name: str
    module: str
    class_name: str
    env_ids: tuple[str, ...]
    off_policy: bool = False

    @property
    def cls(self):
        """The algorithm's class (imports SB3)."""
        return getattr(importlib.import_module(self.module), self.class_name)


ALGOS: dict[str, AlgoSpec] = {
    "ppo": AlgoSpec("ppo", "stable_baselines3", "PPO", BOX_IDS),
    "a2c": AlgoSpec("a2c", "stable_baselines3", "A2C", BOX_IDS),
    "sac": AlgoSpec("sac", "stable_baselines3", "SAC", BOX_IDS, off_policy=True),
    "dqn": AlgoSpec("dqn", "stable_baselines3", "DQN", DISCRETE_IDS, off_policy=True),
    "maskable_ppo": AlgoSpec("maskable_ppo", "sb3_contrib", "MaskablePPO", DISCRETE_IDS),
}


def register_algo(spec: AlgoSpec) -> AlgoSpec:
    """Add an algorithm to :data:`ALGOS` (idempotent for the same spec).

    The package that defines the algorithm registers it on import (``agents`` registers
    ``hybrid_ppo``), so that the training CLI, :func:`load_agent` and the benchmark find it by
    name while this floor imports nothing above it.

    Returns:
        ``spec``.

    Raises:
        ValueError: when another algorithm already has the name.
    """
    known = ALGOS.get(spec.name)
    if known is not None and known != spec:
        raise ValueError(f"algorithm {spec.name!r} is already registered as {known}")
    ALGOS[spec.name] = spec
    return spec


def canonical_id(env_id: str) -> str:
    """The registered id without the ``wag_gym:`` module prefix."""
    return env_id.removeprefix("wag_gym:")


def get_algo(algo: str, env_id: str) -> AlgoSpec:
    """The algorithm ``algo``, checked against the environment id.

    Raises:
        UsageError: for an unknown algorithm or an id whose action space it does not fit.
    """
    if algo not in ALGOS:
        raise UsageError(f"unknown algo {algo!r}; choose one of {', '.join(ALGOS)}")
    spec = ALGOS[algo]
    if canonical_id(env_id) not in spec.env_ids:
        raise UsageError(
            f"algo {algo} cannot train on {env_id!r}; allowed env ids: {', '.join(spec.env_ids)}"
        )
    return spec


# ---------------------------------------------------------------------------- the policy
@dataclass
class SB3Policy:
    """A Stable-Baselines3 / sb3-contrib model as a harness policy on the native environment.

    The model acts in the action encoding it was trained in (read from ``model.action_space``):
    ``Discrete(16 K)`` (K switching-time bins), ``Box(17,)``, the flat hybrid layout
    ``Box(1 + d,)`` of a hybrid-action agent (:func:`~wag_gym.envs.encodings.hybrid_box`: mode,
    then its ``d`` parameters) or the native ``Tuple``; its action is decoded into the native
    action with the encoding's own decoder (:func:`~wag_gym.envs.encodings.decode_discrete`,
    :func:`~wag_gym.envs.encodings.decode_box` with the native masks,
    :func:`~wag_gym.envs.encodings.decode_hybrid` with the native action space), so an agent
    trained on any id evaluates on any id: they share the observation. A model whose
    ``predict`` takes ``action_masks`` (MaskablePPO, HybridPPO) gets them (the native masks
    repeated per bin for the discrete encoding). Observations are normalised with the run's
    ``VecNormalize`` statistics when it was trained with them (``obs_normalizer``; by default
    the model's own live ``VecNormalize`` during training).

    A deterministic ``MaskablePPO`` with a discrete action space acts by its policy's own forward
    pass under ``torch.no_grad()``: the features, the actor's latent, the logits and the mode of
    sb3-contrib's ``MaskableCategorical`` on the masks, which is what ``predict`` computes, without
    its per-call bookkeeping (training-mode switch, observation checks, distribution argument
    validation). It gives the same actions (the tests compare them) and saves about 0.1-0.3 ms
    of ``predict``'s 0.3-1 ms per decision. Other models use ``predict``.

    With the ``redundancy`` encodings (``Box(18,)``; ``Discrete(16 K L)`` with ``L``
    ``null_levels``) the decoded native action carries the ``null_motion`` parameter too.

    Args:
        model: The trained model (``predict(obs, deterministic=..., [action_masks=...])``).
        deterministic: Passed to ``predict``.
        name: Name in tables (default the model's class name).
        obs_normalizer: A ``VecNormalize`` whose ``normalize_obs`` applies to observations
            (default: ``model.get_vec_normalize_env()``, None without normalisation).
        null_levels: The ``null_motion`` levels of a discrete encoding trained with
            ``redundancy=True`` (:class:`~wag_gym.envs.encodings.DiscreteActions`), else None.
    """

    model: object
    deterministic: bool = True
    name: str = ""
    obs_normalizer: object | None = None
    null_levels: tuple[float, ...] | None = None
    n_evaluations: int | None = field(default=None, init=False)
    planned_cost: float | None = field(default=None, init=False)

    def __post_init__(self) -> None:
        from gymnasium import spaces

        space = self.model.action_space
        levels = 1 if self.null_levels is None else len(self.null_levels)
        self.redundancy = self.null_levels is not None
        if (
            isinstance(space, spaces.Discrete)
            and space.n % (N_MODES * levels) == 0
            and space.n // (N_MODES * levels) >= 2
        ):
            self.encoding, self.bins = "discrete", int(space.n) // (N_MODES * levels)
        elif isinstance(space, spaces.Box) and space.shape in ((N_MODES + 1,), (N_MODES + 2,)):
            self.encoding, self.bins = "box", 0
            self.redundancy = space.shape == (N_MODES + 2,)
        elif _is_hybrid_box(space):
            self.encoding, self.bins = "hybrid", 0
            self.redundancy = space.shape == (3,)
        elif isinstance(space, spaces.Tuple):
            self.encoding, self.bins = "native", 0
        else:
            raise ValueError(
                f"cannot decode the action space {space} of {type(self.model).__name__}: "
                f"expected Discrete(16 K), Box(17,), the flat hybrid Box(2,) or Box(3,) or the "
                f"native Tuple of WholeArmGrasp-v0"
            )
        from wag_gym.envs import encodings  # bound once: act() runs at every decision

        self._native = encodings.native_action_of
        self._decode = {
            "discrete": encodings.decode_discrete,
            "box": encodings.decode_box,
            "hybrid": encodings.decode_hybrid,
        }.get(self.encoding)
        self.name = self.name or type(self.model).__name__
        if self.obs_normalizer is None and hasattr(self.model, "get_vec_normalize_env"):
            self.obs_normalizer = self.model.get_vec_normalize_env()
        self.maskable = "action_masks" in inspect.signature(self.model.predict).parameters
        self._forward = self.maskable and self.deterministic and self.encoding == "discrete"
        if self._forward:
            from sb3_contrib.common.maskable.policies import MaskableActorCriticPolicy

            policy = self.model.policy
            flat = isinstance(policy.observation_space, spaces.Box)
            self._forward = isinstance(policy, MaskableActorCriticPolicy) and flat
            if self._forward:
                policy.set_training_mode(False)  # what predict does on every call
        self._warm_up()

    def _warm_up(self) -> None:
        """One throw-away action on a zero observation, so that torch's one-off first-call
        setup (about 10 ms) is counted as loading the model, not as the first task's decision
        time."""
        obs = np.zeros(self.model.observation_space.shape, dtype=np.float32)
        if self._forward:
            self._masked_mode(obs, np.ones(self.model.action_space.n, dtype=bool))
        else:
            self.model.predict(obs, deterministic=self.deterministic)

    def reset(self, env) -> None:
        """Nothing to prepare (the model is stateless between episodes)."""

    def act(self, obs: np.ndarray, env):
        """The model's action, decoded to the native one.

        Args:
            obs: The observation (raw; normalised here when the run was trained so).
            env: The unwrapped environment.

        Returns:
            A native action ``(mode index, np.array([u]))``.
        """
        if self.obs_normalizer is not None:
            obs = self.obs_normalizer.normalize_obs(obs).astype(np.float32)
        kwargs = {"deterministic": self.deterministic}
        native_masks = None
        if self.maskable or self.encoding == "box":
            native_masks = np.asarray(env.action_masks(), dtype=bool)
        if self.maskable:
            masks = native_masks
            if self.encoding == "discrete":
                masks = self._per_action(masks)
            kwargs["action_masks"] = masks
        if self._forward:
            action = self._masked_mode(obs, kwargs["action_masks"])
        else:
            action, _ = self.model.predict(obs, **kwargs)
        if self.encoding == "discrete":
            return self._native(*self._decode(action, self.bins, self.null_levels))
        if self.encoding == "box":
            return self._native(*self._decode(action, native_masks, self.redundancy))
        if self.encoding == "hybrid":
            mode, params = self._decode(action, env.action_space)
            return self._native(mode, *params)
        return action

    def action_ranking(self, obs: np.ndarray, env) -> list:
        """The encoding's actions the masks allow, most probable first, as native actions.

        The order a search guided by the agent tries them in
        (:class:`baselines.policies.GuidedPolicy`); its first entry is :meth:`act`'s action.
        Ties keep the encoding's index order.

        Args:
            obs: The observation (raw; normalised here when the run was trained so).
            env: The unwrapped environment (its ``action_masks()``).

        Returns:
            Native actions ``(mode index, params)``.

        Raises:
            ValueError: for a model that is not a deterministic maskable agent of the discrete
                encoding (only its distribution over a finite action set gives an order).
        """
        masks = self.encoding_masks(env)
        return self.rank(self.action_probs(obs, masks), masks)

    @property
    def rankable(self) -> bool:
        """Whether the agent has :meth:`action_probs` and :meth:`action_ranking`: a deterministic
        ``MaskablePPO`` of the discrete encoding."""
        return self._forward

    def encoding_masks(self, env) -> np.ndarray:
        """The env's mode masks over the discrete encoding's actions (repeated per time bin and
        null level)."""
        return self._per_action(np.asarray(env.action_masks(), dtype=bool))

    def _per_action(self, native_masks: np.ndarray) -> np.ndarray:
        """Native mode masks repeated over each mode's actions of the discrete encoding."""
        return np.repeat(native_masks, self.bins * (len(self.null_levels or ()) or 1))

    def action_probs(self, obs: np.ndarray, masks: np.ndarray) -> np.ndarray:
        """The masked probabilities of the discrete encoding's actions at ``obs``.

        Args:
            obs: The observation (raw; normalised here when the run was trained so).
            masks: :meth:`encoding_masks` of the env.

        Raises:
            ValueError: for a model that is not a deterministic maskable agent of the discrete
                encoding.
        """
        if not self.rankable:
            raise ValueError(
                f"action_ranking needs a deterministic MaskablePPO of the discrete encoding, got "
                f"{type(self.model).__name__} with the {self.encoding} encoding"
            )
        if self.obs_normalizer is not None:
            obs = self.obs_normalizer.normalize_obs(obs).astype(np.float32)
        return self._masked_probs(obs, masks)

    def rank(self, probs: np.ndarray, masks: np.ndarray) -> list:
        """The allowed actions of the discrete encoding by ``probs``, most probable first (ties
        in index order), as native actions."""
        order = np.argsort(-probs, kind="stable")[: int(masks.sum())]
        return [self._native(*self._decode(int(a), self.bins, self.null_levels)) for a in order]

    def _masked_mode(self, obs: np.ndarray, masks: np.ndarray) -> np.ndarray:
        """``model.predict(obs, deterministic=True, action_masks=masks)[0]`` of a MaskablePPO:
        the mode ``argmax(probs)`` of :meth:`_masked_probs`."""
        return np.argmax(self._masked_probs(obs, masks)).reshape(())

    def _masked_probs(self, obs: np.ndarray, masks: np.ndarray) -> np.ndarray:
        """The masked action probabilities of a MaskablePPO for one observation.

        The steps of ``MaskableActorCriticPolicy.predict``: the observation as a batch of one
        (``obs_to_tensor``), the actor's logits, and the probabilities of
        ``MaskableCategorical(logits, masks=masks)`` by the same tensor operations (normalise,
        mask to sb3-contrib's -1e8, normalise again, softmax): the same numbers, bit for bit,
        without constructing the two distributions per call.
        """
        import torch

        policy = self.model.policy
        with torch.no_grad():
            x = torch.as_tensor(np.asarray(obs)).reshape((-1, *policy.observation_space.shape))
            features = policy.extract_features(x, policy.pi_features_extractor)
            logits = policy.action_net(policy.mlp_extractor.forward_actor(features))
            logits = logits.view(-1, policy.action_dist.action_dim)
            logits = logits - logits.logsumexp(dim=-1, keepdim=True)
            keep = torch.as_tensor(masks, dtype=torch.bool).reshape(logits.shape)
            logits = torch.where(keep, logits, torch.tensor(-1e8, dtype=logits.dtype))
            logits = logits - logits.logsumexp(dim=-1, keepdim=True)
            return torch.softmax(logits, dim=-1).numpy()[0]


class AgentEnsemble:
    """Several agents of one discrete encoding as one: the mean of their masked probabilities.

    Each member is a deterministic discrete ``MaskablePPO`` (:meth:`SB3Policy.action_probs`),
    e.g. the clones of one config taught from different seeds. The ensemble ranks the allowed
    actions by the members' mean probability (ties in index order) and acts by the first, so a
    :class:`baselines.policies.GuidedPolicy` searches the actions the members agree on first.
    The masks are computed once per decision.

    When every member's actor is the same plain MLP (a flat observation, linear layers with
    tanh or ReLU between them: SB3's default), the members' actors run as one stacked float32
    forward pass in numpy (:class:`StackedActors`), about ten times faster than their torch
    passes one by one, which a search guided by the ensemble calls at every decision state. Its
    probabilities agree with the torch passes' mean to float32 rounding (the tests compare them
    and the rankings), not bit for bit. Other members each run their own torch pass.

    Args:
        members: Two or more :class:`SB3Policy` of the same encoding (time bins and null
            levels).
        name: Name in tables.
        stacked: Use the stacked pass where the members allow it (False: always their own torch
            passes, as ``experiments.speed.ranking`` times them).

    Attributes:
        stacked: The members' :class:`StackedActors`, or None where they run their own passes.

    Raises:
        ValueError: for fewer than two members, a member that is not a deterministic maskable
            agent of the discrete encoding, members of different encodings, or a ``stacked``
            that is not True or False.
    """

    #: An ensemble ranks its actions (it is built of rankable members only).
    rankable = True

    def __init__(self, members, name: str = "ensemble", stacked: bool = True) -> None:
        members = list(members)
        if len(members) < 2:
            raise ValueError(f"an ensemble needs at least two agents, got {len(members)}")
        if not isinstance(stacked, (bool, np.bool_)):
            raise ValueError(f"stacked must be True or False, got {stacked!r}")
        for m in members:
            if not getattr(m, "rankable", False):
                raise ValueError(
                    f"an ensemble member must be a deterministic MaskablePPO of the discrete "
                    f"encoding, got {getattr(m, 'name', type(m).__name__)!r}"
                )
        lead = members[0]
        for m in members[1:]:
            if (m.bins, m.null_levels) != (lead.bins, lead.null_levels):
                raise ValueError(
                    f"ensemble members must share the encoding: {lead.name!r} has {lead.bins} time "
                    f"bins and null levels {lead.null_levels}, {m.name!r} {m.bins} and "
                    f"{m.null_levels}"
                )
        self.members = members
        self.name = name
        self.stacked = StackedActors.of(members) if stacked else None
        self.n_evaluations: int | None = None
        self.planned_cost: float | None = None

    def reset(self, env) -> None:
        for m in self.members:
            m.reset(env)

    @property
    def bins(self) -> int:
        return self.members[0].bins

    @property
    def null_levels(self):
        return self.members[0].null_levels

    def encoding_masks(self, env) -> np.ndarray:
        """The env's mode masks over the encoding's actions (:meth:`SB3Policy.encoding_masks`)."""
        return self.members[0].encoding_masks(env)

    def action_probs(self, obs: np.ndarray, masks: np.ndarray) -> np.ndarray:
        """The members' mean masked probabilities of the encoding's actions at ``obs``."""
        if self.stacked is not None:
            return self.stacked.probs(obs, masks).mean(axis=0)
        return np.mean([m.action_probs(obs, masks) for m in self.members], axis=0)

    def rank(self, probs: np.ndarray, masks: np.ndarray) -> list:
        """The allowed actions by ``probs``, most probable first (:meth:`SB3Policy.rank`)."""
        return self.members[0].rank(probs, masks)

    def action_ranking(self, obs: np.ndarray, env) -> list:
        """The allowed actions by the members' mean probability, most probable first, as native
        actions (:meth:`SB3Policy.action_ranking` of the mean)."""
        masks = self.encoding_masks(env)
        return self.rank(self.action_probs(obs, masks), masks)

    def act(self, obs: np.ndarray, env):
        """The most probable allowed action of the members' mean."""
        return self.action_ranking(obs, env)[0]


class StackedActors:
    """The actors of several deterministic discrete ``MaskablePPO`` agents of one plain MLP
    architecture as one stacked float32 forward pass in numpy.

    Member ``k``'s masked probabilities are those of :meth:`SB3Policy.action_probs` (its
    observation normalised by its own statistics, its actor's logits, the softmax over the
    allowed actions, every other action 0), to float32 rounding: the same layers in the same
    precision, summed in another order. Built by :meth:`of` (None where a member's actor is not
    a plain MLP).
    """

    #: The activations of SB3's ``activation_fn`` this pass knows, by torch class name.
    ACTIVATIONS = {"Tanh": np.tanh, "ReLU": lambda x: np.maximum(x, np.float32(0.0))}

    def __init__(self, normalizers: list, layers: list) -> None:
        self.normalizers = normalizers
        self.layers = layers  # [(weights (k, in, out), biases (k, 1, out), activation or None)]

    @classmethod
    def of(cls, members) -> StackedActors | None:
        """The stacked actors of ``members``, or None when one's actor is not a plain MLP of
        the same shapes and activations as the others' (flat features, ``Linear`` layers with
        :attr:`ACTIVATIONS` between them)."""
        import torch
        from stable_baselines3.common.torch_layers import FlattenExtractor

        per_member = []
        for m in members:
            policy = m.model.policy
            if not isinstance(policy.pi_features_extractor, FlattenExtractor):
                return None
            modules = [*policy.mlp_extractor.policy_net, policy.action_net]
            layers = []
            for module in modules:
                if isinstance(module, torch.nn.Linear):
                    weights = module.weight.detach().numpy().T.astype(np.float32)
                    layers.append([weights, module.bias.detach().numpy().astype(np.float32), None])
                elif type(module).__name__ in cls.ACTIVATIONS and layers and layers[-1][2] is None:
                    layers[-1][2] = type(module).__name__
                else:
                    return None
            per_member.append(layers)
        shapes = {tuple((w.shape, act) for w, _, act in layers) for layers in per_member}
        if len(shapes) != 1:
            return None
        stacked = []
        for i, (_, _, act) in enumerate(per_member[0]):
            weights = np.stack([layers[i][0] for layers in per_member])
            biases = np.stack([layers[i][1] for layers in per_member])[:, None, :]
            stacked.append((weights, biases, None if act is None else cls.ACTIVATIONS[act]))
        return cls([m.obs_normalizer for m in members], stacked)

    def probs(self, obs: np.ndarray, masks: np.ndarray) -> np.ndarray:
        """Each member's masked probabilities at ``obs`` (raw), shape ``(members, actions)``."""
        x = np.stack(
            [
                np.asarray(obs if n is None else n.normalize_obs(obs), dtype=np.float32)
                for n in self.normalizers
            ]
        )[:, None, :]
        for weights, biases, activation in self.layers:
            x = x @ weights + biases
            if activation is not None:
                x = activation(x)
        keep = np.asarray(masks, dtype=bool)
        if not keep.any():
            return np.zeros((len(self.normalizers), keep.size), dtype=np.float32)
        logits = np.where(keep, x[:, 0, :], np.float32(-np.inf))
        e = np.exp(logits - logits.max(axis=1, keepdims=True))
        return e / e.sum(axis=1, keepdims=True)


def _is_hybrid_box(space) -> bool:
    """Whether ``space`` is the flat hybrid layout over the 16 modes with 1 or 2 parameters."""
    from wag_gym.envs.encodings import hybrid_box_dims

    try:
        return hybrid_box_dims(space) in ((N_MODES, 1), (N_MODES, 2))
    except ValueError:
        return False


# ---------------------------------------------------------------------------- the run format
def sibling_path(model_path: str | Path, kind: str) -> Path:
    """Where the ``kind`` (``vecnormalize`` or ``replay_buffer``) file of a saved model lives.

    ``CheckpointCallback`` names ``rl_model_1000_steps.zip`` ->
    ``rl_model_vecnormalize_1000_steps.pkl``; a final model ``model.zip`` -> ``vecnormalize.pkl``
    in the same directory.
    """
    path = Path(model_path)
    match = re.fullmatch(r"(.*)_(\d+)_steps\.zip", path.name)
    if match:
        return path.with_name(f"{match.group(1)}_{kind}_{match.group(2)}_steps.pkl")
    return path.with_name(f"{kind}.pkl")


def write_run_info(out: Path, config: dict) -> None:
    """Write ``config.yaml`` (the exact resolved config) and ``versions.json`` into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    (out / "versions.json").write_text(json.dumps(versions(), indent=2) + "\n")


def save_run(out: Path, model, config: dict, save_replay_buffer: bool = False) -> Path:
    """Save the final model with its ``VecNormalize`` statistics, config and versions.

    Writes ``model.zip``, ``vecnormalize.pkl`` (if any), ``replay_buffer.pkl`` (off-policy, if
    asked) and, with :func:`write_run_info`, ``config.yaml`` and ``versions.json``.

    Returns:
        The model's path.
    """
    path = out / "model.zip"
    write_run_info(out, config)
    model.save(path)
    vecnormalize = model.get_vec_normalize_env()
    if vecnormalize is not None:
        vecnormalize.save(str(sibling_path(path, "vecnormalize")))
    if save_replay_buffer and getattr(model, "replay_buffer", None) is not None:
        model.save_replay_buffer(sibling_path(path, "replay_buffer"))
    return path


def load_model(spec: AlgoSpec, path: str | Path, env=None, load_replay_buffer: bool = True):
    """Load a saved model (final or checkpoint) on the CPU, with its replay buffer if present."""
    model = spec.cls.load(str(path), env=env, device="cpu")
    buffer = sibling_path(path, "replay_buffer")
    if spec.off_policy and load_replay_buffer and buffer.is_file():
        model.load_replay_buffer(buffer)
    return model


def read_run_config(run: str | Path) -> dict:
    """The ``config.yaml`` of a run directory (or of the directory of a ``.zip`` in one).

    Raises:
        UsageError: when ``run`` is not a run directory or its config lacks ``algo``/``env_id``.
    """
    path = Path(run)
    if path.suffix == ".zip" and path.is_file():
        path = path.parent
    cfg_path = path / "config.yaml"
    if not (path / "model.zip").is_file() or not cfg_path.is_file():
        raise UsageError(
            f"{str(run)!r} is not a training run: expected a directory with model.zip and "
            f"config.yaml (the output of python -m agents.train)"
        )
    try:
        config = yaml.safe_load(cfg_path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise UsageError(f"{str(cfg_path)!r} is not valid YAML ({exc})") from None
    missing = [k for k in ("algo", "env_id") if not isinstance(config, dict) or k not in config]
    if missing:
        raise UsageError(f"{str(cfg_path)!r} lacks {', '.join(missing)}: not a training run config")
    if config["algo"] not in ALGOS:
        raise UsageError(
            f"{str(cfg_path)!r}: unknown algo {config['algo']!r}; known: {', '.join(ALGOS)} "
            "(the agents package's own algorithms, e.g. hybrid_ppo, register on 'import agents')"
        )
    return config


def load_agent(run: str | Path, deterministic: bool = True, name: str | None = None) -> SB3Policy:
    """A training run (:func:`save_run`'s directory) as a harness policy.

    Args:
        run: The run's directory (``model.zip``, ``config.yaml``, ...).
        deterministic: Act deterministically.
        name: Name in tables (default the run's algorithm).

    Raises:
        UsageError: when ``run`` is not a run directory (see :func:`read_run_config`).
    """
    path = Path(run)
    if path.suffix == ".zip":
        path = path.parent
    config = read_run_config(path)
    spec = ALGOS[config["algo"]]
    model = load_model(spec, path / "model.zip", load_replay_buffer=False)
    normalizer = None
    stats = sibling_path(path / "model.zip", "vecnormalize")
    if stats.is_file():
        with stats.open("rb") as fh:
            normalizer = pickle.load(fh)  # VecNormalize without its venv: normalize_obs only
        normalizer.training = False
        normalizer.norm_reward = False
    import gymnasium as gym

    import wag_gym  # noqa: F401  (registers the ids)

    env_kwargs = {
        **gym.spec(canonical_id(config["env_id"])).kwargs,
        **(config.get("env_kwargs") or {}),
    }
    levels = env_kwargs.get("null_levels") if env_kwargs.get("redundancy") else None
    return SB3Policy(
        model,
        deterministic=deterministic,
        name=name or config["algo"],
        obs_normalizer=normalizer,
        null_levels=None if levels is None else tuple(float(v) for v in levels),
    )


def load_ensemble(runs, name: str = "ensemble") -> AgentEnsemble:
    """Training runs (:func:`load_agent`, deterministic) as one :class:`AgentEnsemble`; member
    ``k`` is named ``"{name} ({run})"``.

    Raises:
        UsageError: when a run is not a run directory.
        ValueError: when the runs cannot form an ensemble (see :class:`AgentEnsemble`).
    """
    return AgentEnsemble([load_agent(run, name=f"{name} ({run})") for run in runs], name=name)


def _wag_gym_version() -> str:
    try:
        return importlib.metadata.version("wag_gym")
    except importlib.metadata.PackageNotFoundError:  # not installed: the source tree's version
        import wag_gym

        root = Path(wag_gym.__file__).resolve().parent.parent
        try:  # (tomllib is Python >= 3.11; the project supports 3.10)
            text = (root / "pyproject.toml").read_text()
            match = re.search(r'^version\s*=\s*"([^"]+)"', text, re.MULTILINE)
            version = match.group(1) if match else "unknown"
        except OSError:
            version = "unknown"
        try:
            commit = subprocess.run(
                ["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                capture_output=True,
                text=True,
                check=True,
                timeout=10,
            ).stdout.strip()
            return f"{version}+git.{commit}"
        except (OSError, subprocess.SubprocessError):
            return version


def versions() -> dict[str, str]:
    """Versions of python and the packages a run depends on."""
    out = {"python": platform.python_version()}
    for name, dist in (
        ("numpy", "numpy"),
        ("torch", "torch"),
        ("sb3", "stable_baselines3"),
        ("sb3-contrib", "sb3_contrib"),
        ("gymnasium", "gymnasium"),
        ("pybullet", "pybullet"),
    ):
        try:
            out[name] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    out["wag_gym"] = _wag_gym_version()
    return out
