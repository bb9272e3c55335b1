"""The training configs: ``agents/configs/{algo}.yaml``, resolved and split.

A config file has a ``default`` section and one section per environment id; the resolved
config is ``default`` <- section ``env_id`` <- every ``--set key=value`` (YAML values, dotted
keys for nested settings). Its top-level keys are the algorithm's constructor arguments, except
the run settings :data:`RUN_KEYS` (``policy``, ``vec_env``, ``progress_bar``, ``env_kwargs``,
``normalize``, ``eval``, ``checkpoint``), which :func:`run_settings` validates into a
:class:`RunSettings`. Files are read by the project's one loader
(:func:`wag_gym.evaluation.config.read_yaml`); every error is a one-line
:class:`~wag_gym.evaluation.config.UsageError`.
"""

from __future__ import annotations

import copy
import dataclasses
import inspect
import math
import re
import types
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import yaml

from wag_gym.envs import ENV_IDS
from wag_gym.evaluation.config import UsageError, deep_merge, read_yaml
from wag_gym.evaluation.sb3 import AlgoSpec, canonical_id

__all__ = [
    "CONFIG_DIR",
    "RUN_KEYS",
    "RunSettings",
    "EvalSettings",
    "parse_overrides",
    "MISMATCH_LAYER",
    "resolve_config",
    "split_config",
    "run_settings",
    "check_hyperparameters",
]

CONFIG_DIR = Path(__file__).resolve().parent / "configs"


#: Top-level config keys that are run settings, not constructor arguments of the algorithm.
RUN_KEYS = ("policy", "vec_env", "progress_bar", "env_kwargs", "normalize", "eval", "checkpoint")
#: Constructor arguments the CLI owns (seed) or fixes (the rest).
_RESERVED = {"self", "policy", "env", "seed", "device", "verbose", "tensorboard_log"}
_ACTIVATIONS = ("tanh", "relu", "elu")  # names of torch.nn.Tanh, ReLU, ELU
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


#: What a mismatch id's config gets over ``default`` (see :func:`resolve_config`).
MISMATCH_LAYER = {"env_kwargs": {"physics": "pybullet"}, "eval": {"physics": "pybullet"}}


def resolve_config(
    algo: str, env_id: str, path: str | Path | None = None, overrides: Sequence = ()
) -> dict:
    """The resolved config: ``default`` <- section ``env_id`` <- ``overrides``.

    A mismatch id (registered with ``mismatch=True``: its plant draw lives only in PyBullet, so
    ``physics="model"`` would train on the model's world) gets :data:`MISMATCH_LAYER`
    (``physics="pybullet"`` for training and evaluation) over ``default``, under its section.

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
    data = read_yaml(path) or {}
    if not isinstance(data, dict):
        raise UsageError(f"config file {str(path)!r} must map sections to settings")
    bad = sorted(set(data) - {"default", *ENV_IDS})
    if bad:
        raise UsageError(f"config file {str(path)!r}: sections {bad} are not 'default' or env ids")
    config = data.get("default") or {}
    if gym.spec(canonical_id(env_id)).kwargs.get("mismatch"):
        config = deep_merge(config, MISMATCH_LAYER)
    config = deep_merge(config, data.get(canonical_id(env_id)) or {})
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
        import torch

        hyper["policy_kwargs"]["activation_fn"] = {
            "tanh": torch.nn.Tanh,
            "relu": torch.nn.ReLU,
            "elu": torch.nn.ELU,
        }[act]
    return settings, hyper


# ---------------------------------------------------------------------------- hyperparameters
#: Hyperparameters that must be integers >= 1.
POSITIVE_INTS = (
    "n_steps",
    "batch_size",
    "n_epochs",
    "buffer_size",
    "target_update_interval",
    "stats_window_size",
    "train_freq",
)
#: Hyperparameters that must be integers >= 0.
NON_NEGATIVE_INTS = ("learning_starts",)
#: Hyperparameters that must be numbers > 0.
POSITIVE_NUMBERS = (
    "learning_rate",
    "clip_range",
    "clip_range_vf",
    "max_grad_norm",
    "rms_prop_eps",
    "target_kl",
)
#: Hyperparameters that must be numbers in [0, 1].
UNIT_INTERVAL = (
    "gamma",
    "gae_lambda",
    "exploration_fraction",
    "exploration_initial_eps",
    "exploration_final_eps",
)
#: Hyperparameters that must be numbers >= 0.
NON_NEGATIVE_NUMBERS = ("ent_coef", "vf_coef")


def _describe(annotation: Any) -> str:
    """What a constructor annotation asks for, in words."""
    if annotation is bool:
        return "true or false"
    if annotation is int:
        return "an integer"
    if annotation is float:
        return "a finite number"
    if annotation is str:
        return "a string"
    if annotation is type(None):
        return "null"
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        words = [_describe(a) for a in typing.get_args(annotation)]
        return " or ".join(dict.fromkeys(w for w in words if w))
    if origin is dict:
        return "a mapping"
    if origin is tuple:
        return "a list [" + ", ".join(_describe(a) for a in typing.get_args(annotation)) + "]"
    if origin is Callable or annotation is typing.Any:
        return ""  # a schedule cannot come from YAML; Any needs no words
    return getattr(annotation, "__name__", str(annotation))


def _fits(value: Any, annotation: Any) -> bool:
    """Whether a YAML value fits a constructor annotation (ints count as floats, bools do not)."""
    if annotation is typing.Any or annotation is inspect.Parameter.empty:
        return True
    if annotation is bool:
        return isinstance(value, bool)
    if annotation is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if annotation is float:
        return (
            isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        )
    if annotation is type(None):
        return value is None
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        return any(_fits(value, a) for a in typing.get_args(annotation))
    if origin is dict:
        return isinstance(value, dict)
    if origin is tuple:
        args = typing.get_args(annotation)
        return (
            isinstance(value, (list, tuple))
            and len(value) == len(args)
            and all(_fits(v, a) for v, a in zip(value, args))
        )
    if origin is Callable:
        return callable(value)
    if isinstance(annotation, type):
        return isinstance(value, annotation)
    return True  # an annotation this check does not understand: the constructor decides


def check_hyperparameters(spec: AlgoSpec, hyper: dict, n_envs: int = 1) -> dict:
    """Check the constructor arguments of a resolved config: types, then ranges.

    Types come from the annotations of ``spec.cls.__init__`` (``learning_rate: float |
    Schedule`` takes a number, ``n_steps: int`` an integer, ...); the ranges from
    :data:`POSITIVE_INTS`, :data:`NON_NEGATIVE_INTS`, :data:`POSITIVE_NUMBERS`,
    :data:`UNIT_INTERVAL` and :data:`NON_NEGATIVE_NUMBERS`, plus ``gradient_steps`` (>= 1, or
    -1: as many as steps collected), ``sde_sample_freq`` (>= -1) and ``tau`` (in (0, 1]).
    With ``normalize_advantage`` a (mini)batch needs two samples or more (PPO's ``batch_size``,
    A2C's ``n_steps x n_envs``).

    Args:
        spec: The algorithm.
        hyper: Its constructor arguments (from :func:`split_config`).
        n_envs: The number of training environments.

    Returns:
        ``hyper``, with a YAML list for a tuple argument (``train_freq: [4, step]``) as a tuple.

    Raises:
        UsageError: naming the first bad key, its value and what was expected.
    """
    params = inspect.signature(spec.cls.__init__).parameters
    for key, value in hyper.items():
        annotation = params[key].annotation
        if not _fits(value, annotation):
            raise UsageError(
                f"hyperparameter {key} must be {_describe(annotation)} for "
                f"{spec.cls.__name__}, got {value!r}"
            )
        if typing.get_origin(annotation) is not None and isinstance(value, list):
            if any(typing.get_origin(a) is tuple for a in typing.get_args(annotation)):
                hyper[key] = value = tuple(value)
        number = value[0] if isinstance(value, tuple) else value
        if isinstance(number, bool) or not isinstance(number, (int, float)):
            continue  # e.g. ent_coef: auto, policy_kwargs: {...}
        wanted = None
        if key in POSITIVE_INTS and not number >= 1:
            wanted = "an integer >= 1"
        elif key in NON_NEGATIVE_INTS and not number >= 0:
            wanted = "an integer >= 0"
        elif key in POSITIVE_NUMBERS and not number > 0:
            wanted = "a number > 0"
        elif key in UNIT_INTERVAL and not 0 <= number <= 1:
            wanted = "a number in [0, 1]"
        elif key in NON_NEGATIVE_NUMBERS and not number >= 0:
            wanted = "a number >= 0"
        elif key == "gradient_steps" and not (number >= 1 or number == -1):
            wanted = "an integer >= 1, or -1"
        elif key == "sde_sample_freq" and not number >= -1:
            wanted = "an integer >= -1"
        elif key == "tau" and not 0 < number <= 1:
            wanted = "a number in (0, 1]"
        if wanted:
            raise UsageError(f"hyperparameter {key} must be {wanted}, got {value!r}")
    # advantage normalisation divides by the std of a minibatch: one sample gives NaN
    normalize = hyper.get("normalize_advantage", params.get("normalize_advantage"))
    normalize = normalize.default if isinstance(normalize, inspect.Parameter) else normalize
    if normalize is True:
        if "n_epochs" in params:  # PPO, MaskablePPO: minibatches of batch_size
            size, what = hyper.get("batch_size", params["batch_size"].default), "batch_size"
        else:  # A2C: one batch of n_steps x n_envs
            size, what = (
                hyper.get("n_steps", params["n_steps"].default) * n_envs,
                "n_steps x n_envs",
            )
        if size is not None and size < 2:
            raise UsageError(
                f"hyperparameter {what} = {size} must be >= 2 with normalize_advantage: true "
                f"(the advantages of one sample have no std)"
            )
    return hyper
