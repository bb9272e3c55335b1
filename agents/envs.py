"""The training and evaluation environments of the agents, and their evaluation.

Every environment of a run, the learner's and each ``SubprocVecEnv`` worker's, is made by
:func:`make_env`; :func:`make_train_env` vectorises them (Monitor-wrapped, seeded, optionally
``VecNormalize``); the periodic evaluation runs the model through the project's one harness
(:func:`wag_gym.evaluation.harness.evaluate`) on held-out tasks (:func:`eval_task_seeds`).
"""

from __future__ import annotations

import contextlib
import math
import signal
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecNormalize

import wag_gym  # noqa: F401  (registers the ids)
from agents.config import RunSettings
from wag_gym.evaluation.config import UsageError
from wag_gym.evaluation.harness import EpisodeRecord, evaluate, summarize
from wag_gym.evaluation.sb3 import SB3Policy, canonical_id

__all__ = [
    "gym_id",
    "make_env",
    "make_train_env",
    "make_eval_env",
    "eval_task_seeds",
    "evaluate_model",
    "eval_summary",
    "close_quietly",
]


def gym_id(env_id: str) -> str:
    """The id with the ``wag_gym:`` prefix, so that spawned workers import the package."""
    return f"wag_gym:{canonical_id(env_id)}"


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


def make_eval_env(env_id: str, settings: RunSettings) -> gym.Env:
    """The evaluation environment: the training id and env kwargs with ``eval.physics``."""
    return make_env(env_id, **{**settings.env_kwargs, "physics": settings.eval.physics})


def eval_task_seeds(env_id: str, settings: RunSettings) -> list[int | None]:
    """The evaluation tasks: held-out seeds of the random family, or the default task once.

    The family is the id's registered ``task_family`` unless ``env_kwargs`` override it. On the
    dexterous tier they are the first ``eval.n_episodes`` tasks of its ``train`` split: the
    ``held_out`` split is the benchmark's, and choosing checkpoints on it would leak.

    Raises:
        UsageError: if the held-out seeds overlap the training pool ``0 .. task_pool - 1``.
    """
    kwargs = {**gym.spec(canonical_id(env_id)).kwargs, **settings.env_kwargs}
    if kwargs.get("task_family") == "dexterous":
        from wag_gym.envs.task_family import dexterous_split

        return list(dexterous_split("train")[: settings.eval.n_episodes])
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
    """One episode per task with the harness (masked for MaskablePPO; observations normalised
    with the model's live ``VecNormalize`` when it has one)."""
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


def close_quietly(*envs) -> None:
    """Close environments without raising; ``SubprocVecEnv`` workers that hang are terminated.

    After an interrupt a ``SubprocVecEnv`` may have results pending in its pipes, on which its
    own ``close`` would block; the workers are sent ``close`` directly instead (they read it
    after their last result), joined, and terminated if they do not exit.
    """
    for env in envs:
        if env is None:
            continue
        base = getattr(env, "unwrapped", env)
        if isinstance(base, SubprocVecEnv) and not base.closed:
            for remote in base.remotes:
                with contextlib.suppress(OSError, EOFError):
                    remote.send(("close", None))
            for process in base.processes:
                process.join(timeout=10)
                if process.is_alive():
                    process.terminate()
                    process.join(timeout=5)
            for remote in base.remotes:
                remote.close()
            base.closed = True
        else:
            with contextlib.suppress(Exception):
                env.close()
