"""Shared helpers of the agents, one place each.

* **Algorithms**: :data:`ALGOS` maps a CLI name to its class and the environment ids whose action
  space it fits (:func:`get_algo` validates the pair).
* **Configs**: ``agents/configs/{algo}.yaml`` holds a ``default`` section and one section per
  environment id; :func:`resolve_config` merges ``default`` <- the id's section <- ``--set``
  overrides (:func:`parse_overrides`). Top-level keys are either *run settings*
  (:data:`RUN_KEYS`, parsed into :class:`RunSettings`) or constructor arguments of the algorithm
  (checked against its signature by :func:`split_config`).
* **Environments**: :func:`make_env` (also the ``SubprocVecEnv`` worker entry point),
  :func:`make_train_env` (vectorised, optionally ``VecNormalize``) and :func:`make_eval_env`.
* **Evaluation**: :func:`evaluate_model` runs :mod:`baselines.harness` (the project's one
  evaluation harness) on a model and :func:`eval_summary` reduces it to the evaluation CSV's
  numbers: the *raw* executed torque cost (sum of ``info["cost"]``) of the successful episodes,
  the success rate and the mean raw reward, never a normalised one.
* **Artifacts**: :func:`save_run` / :func:`load_run` (model, ``VecNormalize`` statistics, replay
  buffer, resolved config, :func:`versions`), :func:`sibling_path` for checkpoints.
"""

from __future__ import annotations

import copy
import dataclasses
import importlib.metadata
import inspect
import json
import math
import platform
import re
import signal
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
import yaml
from sb3_contrib import MaskablePPO
from stable_baselines3 import A2C, DQN, PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecNormalize

import wag_gym  # noqa: F401  (registers the ids)
from baselines.harness import EpisodeRecord, SB3Policy, evaluate, summarize
from wag_gym.envs import ENV_IDS

__all__ = [
    "ALGOS",
    "AlgoSpec",
    "BOX_IDS",
    "DISCRETE_IDS",
    "CONFIG_DIR",
    "RUN_KEYS",
    "RunSettings",
    "UsageError",
    "canonical_id",
    "get_algo",
    "parse_overrides",
    "resolve_config",
    "split_config",
    "make_env",
    "make_train_env",
    "make_eval_env",
    "normalized",
    "eval_task_seeds",
    "evaluate_model",
    "eval_summary",
    "sibling_path",
    "write_run_info",
    "save_run",
    "load_run",
    "versions",
]

CONFIG_DIR = Path(__file__).resolve().parent / "configs"
BOX_IDS = ("WholeArmGraspBox-v0", "WholeArmGraspRandomBox-v0")
DISCRETE_IDS = ("WholeArmGraspDiscrete-v0", "WholeArmGraspRandomDiscrete-v0")


class UsageError(ValueError):
    """A bad command line or config value; the CLI reports it on one line and exits with 2."""


# ---------------------------------------------------------------------------- algorithms
@dataclass(frozen=True)
class AlgoSpec:
    """An algorithm of the CLI.

    Attributes:
        name: The CLI name.
        cls: The Stable-Baselines3 / sb3-contrib class.
        env_ids: The environment ids whose action space the algorithm fits.
        off_policy: Whether it has a replay buffer.
    """

    name: str
    cls: type[BaseAlgorithm]
    env_ids: tuple[str, ...]
    off_policy: bool = False


ALGOS: dict[str, AlgoSpec] = {
    "ppo": AlgoSpec("ppo", PPO, BOX_IDS),
    "a2c": AlgoSpec("a2c", A2C, BOX_IDS),
    "sac": AlgoSpec("sac", SAC, BOX_IDS, off_policy=True),
    "dqn": AlgoSpec("dqn", DQN, DISCRETE_IDS, off_policy=True),
    "maskable_ppo": AlgoSpec("maskable_ppo", MaskablePPO, DISCRETE_IDS),
}


def canonical_id(env_id: str) -> str:
    """The registered id without the ``wag_gym:`` module prefix."""
    return env_id.removeprefix("wag_gym:")


def gym_id(env_id: str) -> str:
    """The id with the ``wag_gym:`` prefix, so that spawned workers import the package."""
    return f"wag_gym:{canonical_id(env_id)}"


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


# ---------------------------------------------------------------------------- configs
#: Top-level config keys that are run settings, not constructor arguments of the algorithm.
RUN_KEYS = ("policy", "vec_env", "progress_bar", "env_kwargs", "normalize", "eval", "checkpoint")
#: Constructor arguments the CLI owns (seed) or fixes (the rest).
_RESERVED = {"self", "policy", "env", "seed", "device", "verbose", "tensorboard_log"}
_ACTIVATIONS = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU, "elu": torch.nn.ELU}
_KEY = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)*$")


@dataclass
class NormalizeSettings:
    """``VecNormalize`` options (off by default; the raw cost is what is reported)."""

    enabled: bool = False
    norm_obs: bool = True
    norm_reward: bool = False
    clip_obs: float = 10.0
    clip_reward: float = 10.0


@dataclass
class EvalSettings:
    """Periodic evaluation: every ``freq`` env steps, deterministic policy.

    ``n_episodes`` held-out tasks ``task_seed_start, task_seed_start + 1, ...`` of the randomized
    family for a random-family id; the default task is deterministic, so one episode is its
    whole evaluation. ``physics`` is the evaluation environment's (``"model"`` for speed).
    """

    freq: int = 2000
    n_episodes: int = 10
    physics: str = "model"
    deterministic: bool = True
    task_seed_start: int = 10_000


@dataclass
class CheckpointSettings:
    """``CheckpointCallback`` every ``freq`` env steps (0: none)."""

    freq: int = 10_000
    save_replay_buffer: bool = False


@dataclass
class RunSettings:
    """The run settings of a resolved config (see :data:`RUN_KEYS`)."""

    policy: str = "MlpPolicy"
    vec_env: str = "subproc"
    progress_bar: bool = True
    env_kwargs: dict = field(default_factory=dict)
    normalize: NormalizeSettings = field(default_factory=NormalizeSettings)
    eval: EvalSettings = field(default_factory=EvalSettings)
    checkpoint: CheckpointSettings = field(default_factory=CheckpointSettings)


_NESTED = {"normalize": NormalizeSettings, "eval": EvalSettings, "checkpoint": CheckpointSettings}


def _settings(cls: type, values: Any, where: str):
    """A flat settings dataclass from a mapping, with one-line errors for bad keys or types."""
    if not isinstance(values, dict):
        raise UsageError(f"config key {where!r} must be a mapping, got {values!r}")
    defaults = cls()
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(values) - set(names))
    if unknown:
        raise UsageError(f"unknown config key(s) {unknown} in {where or 'the config'}")
    for name, value in values.items():
        kind = type(getattr(defaults, name))
        if kind is float:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        else:
            ok = isinstance(value, kind) and (kind is bool or not isinstance(value, bool))
        if not ok:
            key = f"{where}.{name}" if where else name
            raise UsageError(f"config key {key} must be of type {kind.__name__}: {value!r}")
    return cls(**values)


def run_settings(config: dict) -> RunSettings:
    """The :class:`RunSettings` of a resolved config (validated)."""
    top = {k: config[k] for k in RUN_KEYS if k in config}
    nested = {name: _settings(cls, top.pop(name, {}) or {}, name) for name, cls in _NESTED.items()}
    settings = dataclasses.replace(_settings(RunSettings, top, ""), **nested)
    if settings.vec_env not in ("subproc", "dummy"):
        raise UsageError(f"vec_env must be 'subproc' or 'dummy', got {settings.vec_env!r}")
    if settings.eval.physics not in ("model", "pybullet"):
        raise UsageError(
            f"eval.physics must be 'model' or 'pybullet', got {settings.eval.physics!r}"
        )
    if settings.eval.freq < 1 or settings.eval.n_episodes < 1 or settings.checkpoint.freq < 0:
        raise UsageError("eval.freq and eval.n_episodes must be >= 1, checkpoint.freq >= 0")
    return settings


def _deep_merge(base: dict, extra: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in extra.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _parse_value(text: str) -> Any:
    """A YAML scalar/list/mapping; also ``1e-3`` (YAML 1.1 reads it as a string)."""
    value = yaml.safe_load(text)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    return value


def parse_overrides(items: Sequence[str]) -> list[tuple[str, Any]]:
    """Parse ``--set key=value`` items (``key`` may be dotted: ``eval.freq=1000``).

    Values are YAML (``[64, 64]``, ``true``, ``{pi: [64], vf: [64]}``), so ``1e-3`` is a number.

    Raises:
        UsageError: for an item that is not ``key=value`` or a value that is not valid YAML.
    """
    out = []
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not _KEY.match(key):
            raise UsageError(
                f"malformed --set {item!r}: expected key=value, e.g. learning_rate=1e-3"
            )
        try:
            out.append((key, _parse_value(text)))
        except yaml.YAMLError as exc:
            msg = str(exc).splitlines()[0]
            raise UsageError(f"malformed --set {item!r}: value is not valid YAML ({msg})") from None
    return out


def resolve_config(
    algo: str, env_id: str, path: str | Path | None = None, overrides: Sequence = ()
) -> dict:
    """The resolved config: ``default`` <- section ``env_id`` <- ``overrides``.

    Args:
        algo: The algorithm (its file ``agents/configs/{algo}.yaml`` unless ``path``).
        env_id: The environment id (with or without the ``wag_gym:`` prefix).
        path: Another config file of the same layout.
        overrides: ``(dotted key, value)`` pairs from :func:`parse_overrides`.

    Raises:
        UsageError: for a missing or malformed file, a section that is not an environment id, or
            an override below a key that is not a mapping.
    """
    path = Path(path) if path is not None else CONFIG_DIR / f"{algo}.yaml"
    if not path.is_file():
        raise UsageError(f"config file {str(path)!r} not found")
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise UsageError(f"config file {str(path)!r} is not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise UsageError(f"config file {str(path)!r} must map sections to settings")
    bad = sorted(set(data) - {"default", *ENV_IDS})
    if bad:
        raise UsageError(f"config file {str(path)!r}: sections {bad} are not 'default' or env ids")
    config = _deep_merge(data.get("default") or {}, data.get(canonical_id(env_id)) or {})
    for key, value in overrides:
        node = config
        *parents, leaf = key.split(".")
        for i, part in enumerate(parents):
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise UsageError(f"--set {key}: {'.'.join(parents[: i + 1])} is not a mapping")
        node[leaf] = value
    return config


def split_config(spec: AlgoSpec, config: dict) -> tuple[RunSettings, dict]:
    """Split a resolved config into run settings and the algorithm's constructor arguments.

    ``policy_kwargs.activation_fn`` may be a name (``tanh``, ``relu``, ``elu``).

    Raises:
        UsageError: for a key that is neither a run setting nor an argument of the algorithm.
    """
    settings = run_settings(config)
    hyper = {k: copy.deepcopy(v) for k, v in config.items() if k not in RUN_KEYS}
    allowed = set(inspect.signature(spec.cls.__init__).parameters) - _RESERVED
    unknown = sorted(set(hyper) - allowed)
    if unknown:
        raise UsageError(
            f"unknown hyperparameter(s) {unknown} for {spec.cls.__name__}; "
            f"see help({spec.cls.__name__}) (run settings: {', '.join(RUN_KEYS)})"
        )
    act = (hyper.get("policy_kwargs") or {}).get("activation_fn")
    if isinstance(act, str):
        if act not in _ACTIVATIONS:
            raise UsageError(f"policy_kwargs.activation_fn must be one of {sorted(_ACTIVATIONS)}")
        hyper["policy_kwargs"]["activation_fn"] = _ACTIVATIONS[act]
    return settings, hyper


# ---------------------------------------------------------------------------- environments
def make_env(env_id: str, *, ignore_sigint: bool = False, **env_kwargs: Any) -> gym.Env:
    """One environment; the entry point of every (worker) environment.

    Pins torch to one thread, which matters in ``SubprocVecEnv`` workers (they import torch
    through Stable-Baselines3); ``agents/__init__`` already capped the BLAS/OpenMP pools.

    Args:
        env_id: A registered id (the ``wag_gym:`` prefix is added).
        ignore_sigint: Ignore SIGINT in this process from now on. :func:`make_train_env` sets it
            in ``SubprocVecEnv`` workers: a Ctrl-C in the terminal reaches the whole process
            group, and only the learner should handle it (it saves the run and closes the
            workers, which would otherwise die mid-step with a chain of tracebacks).
        **env_kwargs: Keyword arguments of the environment (``physics``, ``task_pool``, ...).
    """
    if ignore_sigint:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    torch.set_num_threads(1)
    env_kwargs.setdefault("render_mode", None)  # make_vec_env would ask for rgb_array
    return gym.make(gym_id(env_id), **env_kwargs)


def make_train_env(
    env_id: str,
    n_envs: int,
    seed: int,
    settings: RunSettings,
    gamma: float = 0.99,
    vecnormalize_path: str | Path | None = None,
) -> VecEnv:
    """The vectorised training environment (Monitor-wrapped, seeded, optionally normalised).

    Args:
        env_id: The environment id.
        n_envs: Number of environments (``SubprocVecEnv`` with spawn for ``vec_env: subproc``
            and more than one environment, its workers ignoring SIGINT; else ``DummyVecEnv``).
        seed: Seeds environment ``i`` (and its action space) with ``seed + i``.
        settings: The run settings (``env_kwargs``, ``vec_env``, ``normalize``).
        gamma: The discount of ``VecNormalize``'s reward statistics.
        vecnormalize_path: ``VecNormalize`` statistics to continue from (resume).
    """
    subproc = settings.vec_env == "subproc" and n_envs > 1
    venv = make_vec_env(
        make_env,
        n_envs=n_envs,
        seed=seed,
        env_kwargs={"env_id": env_id, **settings.env_kwargs, "ignore_sigint": subproc},
        vec_env_cls=SubprocVecEnv if subproc else DummyVecEnv,
        vec_env_kwargs={"start_method": "spawn"} if subproc else None,
    )
    norm = settings.normalize
    if not norm.enabled:
        return venv
    if vecnormalize_path is not None and Path(vecnormalize_path).is_file():
        return VecNormalize.load(str(vecnormalize_path), venv)
    return VecNormalize(
        venv,
        norm_obs=norm.norm_obs,
        norm_reward=norm.norm_reward,
        clip_obs=norm.clip_obs,
        clip_reward=norm.clip_reward,
        gamma=gamma,
    )


class _NormalizedObservation(gym.ObservationWrapper):
    """Observations normalised with a (live) ``VecNormalize``'s statistics, for evaluation."""

    def __init__(self, env: gym.Env, vecnormalize: VecNormalize):
        super().__init__(env)
        self.vecnormalize = vecnormalize
        clip = np.float32(vecnormalize.clip_obs)
        self.observation_space = gym.spaces.Box(-clip, clip, env.observation_space.shape)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return self.vecnormalize.normalize_obs(observation).astype(np.float32)


def make_eval_env(env_id: str, settings: RunSettings) -> gym.Env:
    """The evaluation environment: the training id and env kwargs with ``eval.physics``."""
    return make_env(env_id, **{**settings.env_kwargs, "physics": settings.eval.physics})


def normalized(env: gym.Env, vecnormalize: VecNormalize) -> gym.Env:
    """``env`` with observations normalised by ``vecnormalize``'s current statistics.

    The wrapper reads the statistics at every step, so an evaluation environment stays in sync
    with a training ``VecNormalize`` (no copying as in ``sync_envs_normalization``).
    """
    return _NormalizedObservation(env, vecnormalize)


def eval_task_seeds(env_id: str, settings: RunSettings) -> list[int | None]:
    """The evaluation tasks: held-out seeds of the random family, or the default task once.

    The family is the id's registered ``task_family`` unless ``env_kwargs`` override it.

    Raises:
        UsageError: if the held-out seeds overlap the training pool ``0 .. task_pool - 1``.
    """
    kwargs = {**gym.spec(canonical_id(env_id)).kwargs, **settings.env_kwargs}
    if kwargs.get("task_family", "default") != "random":
        return [None]
    start, pool = settings.eval.task_seed_start, kwargs.get("task_pool") or 0
    if start < pool:
        raise UsageError(
            f"eval.task_seed_start={start} overlaps the training tasks (task_pool={pool}): "
            "evaluation tasks must be held out"
        )
    return list(range(start, start + settings.eval.n_episodes))


def evaluate_model(
    model: BaseAlgorithm,
    env: gym.Env,
    task_seeds: Sequence[int | None],
    deterministic: bool = True,
) -> list[EpisodeRecord]:
    """One episode per task with :func:`baselines.harness.evaluate` (masked for MaskablePPO)."""
    return evaluate(SB3Policy(model, deterministic=deterministic), env, task_seeds=task_seeds)


def eval_summary(records: Sequence[EpisodeRecord], reward_scale: float) -> dict[str, float]:
    """The evaluation CSV's numbers for some episodes.

    Returns:
        ``mean_cost``: mean executed raw torque cost over the successful episodes (NaN without
        any); ``success_rate``; ``mean_reward``: the mean raw episode return
        ``-reward_scale * episode_cost`` (the penalties included).
    """
    summary = summarize(records)
    cost = summary["cost_mean"]
    return {
        "mean_cost": math.nan if cost is None else float(cost),
        "success_rate": float(summary["success_rate"]),
        "mean_reward": float(-reward_scale * np.mean([r.episode_cost for r in records])),
    }


# ---------------------------------------------------------------------------- artifacts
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


def save_run(
    out: Path,
    model: BaseAlgorithm,
    config: dict,
    save_replay_buffer: bool = False,
) -> Path:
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


def load_model(
    spec: AlgoSpec, path: str | Path, env: VecEnv | None = None, load_replay_buffer: bool = True
) -> BaseAlgorithm:
    """Load a saved model (final or checkpoint) on the CPU, with its replay buffer if present."""
    model = spec.cls.load(str(path), env=env, device="cpu")
    buffer = sibling_path(path, "replay_buffer")
    if spec.off_policy and load_replay_buffer and buffer.is_file():
        model.load_replay_buffer(buffer)
    return model


def load_run(out: str | Path) -> tuple[BaseAlgorithm, gym.Env, dict]:
    """A saved run: the model, its evaluation environment (normalised if trained so), config.

    Args:
        out: The run's directory (``model.zip``, ``config.yaml``, ...).
    """
    out = Path(out)
    config = yaml.safe_load((out / "config.yaml").read_text())
    spec = get_algo(config["algo"], config["env_id"])
    settings = run_settings(config)
    model = load_model(spec, out / "model.zip", load_replay_buffer=False)
    vecnormalize = None
    stats = sibling_path(out / "model.zip", "vecnormalize")
    if stats.is_file():
        dummy = DummyVecEnv([lambda: make_env(config["env_id"], **settings.env_kwargs)])
        vecnormalize = VecNormalize.load(str(stats), dummy)
        vecnormalize.training = False
        vecnormalize.norm_reward = False
    env = make_eval_env(config["env_id"], settings)
    return model, env if vecnormalize is None else normalized(env, vecnormalize), config


def _wag_gym_version() -> str:
    try:
        return importlib.metadata.version("wag_gym")
    except importlib.metadata.PackageNotFoundError:  # not installed: the source tree's version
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
