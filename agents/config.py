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
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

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
    "resolve_config",
    "split_config",
    "run_settings",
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
    data = read_yaml(path) or {}
    if not isinstance(data, dict):
        raise UsageError(f"config file {str(path)!r} must map sections to settings")
    bad = sorted(set(data) - {"default", *ENV_IDS})
    if bad:
        raise UsageError(f"config file {str(path)!r}: sections {bad} are not 'default' or env ids")
    config = deep_merge(data.get("default") or {}, data.get(canonical_id(env_id)) or {})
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
