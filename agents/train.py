"""Train a Stable-Baselines3 / sb3-contrib agent on a WholeArmGrasp environment.

    python -m agents.train --algo maskable_ppo --env-id WholeArmGraspDiscrete-v0 \\
        --timesteps 20000 --n-envs 2 --seed 0 [--config FILE] [--out DIR] \\
        [--resume CHECKPOINT.zip] [--set key=value ...]

Algorithms and the ids they fit: ``ppo``, ``a2c``, ``sac`` on a Box id
(``WholeArmGraspBox-v0``, ``WholeArmGraspRandomBox-v0``); ``dqn``, ``maskable_ppo`` on a Discrete
id (``WholeArmGraspDiscrete-v0``, ``WholeArmGraspRandomDiscrete-v0``).

**Config.** Hyperparameters and run settings come from ``agents/configs/{algo}.yaml`` (or
``--config``): its ``default`` section, then the section of the env id, then every
``--set key=value`` (YAML values, dotted keys for nested settings: ``--set learning_rate=1e-3
--set eval.freq=1000 --set env_kwargs.task_pool=32``). See :mod:`agents.config` for the layout.

**Outputs** in ``--out`` (default ``runs/{algo}-{env id}-s{seed}``, ``...-resumed`` with
``--resume``): ``progress.csv`` and TensorBoard events (SB3 logger), ``evaluations.csv``
(timesteps, wall_time_s, mean_cost, success_rate, mean_reward: the raw executed torque cost of the
successful episodes and the success from ``info``), ``best_model.zip``, ``checkpoints/``
(``rl_model_{n}_steps.zip`` with the ``VecNormalize`` statistics / replay buffer beside them),
``model.zip`` (+ ``vecnormalize.pkl``), ``config.yaml`` (the exact resolved config) and
``versions.json``.

**Resume.** ``--resume`` loads a checkpoint (or a final ``model.zip``) with the hyperparameters
saved in it, its ``VecNormalize`` statistics and replay buffer when present, and trains
``--timesteps`` *more* steps with ``reset_num_timesteps=False`` (the step count continues). The
run settings (env, evaluation, checkpoints) come from the config as usual.

**Reward scale.** The environment's reward is ``-0.01 x`` the raw torque cost, and a failure
costs 7200 raw (-72). Success rewards are about -1 and differ between good plans by a few
hundredths, so ``VecNormalize(norm_reward=True)`` (whose running return std is dominated by the
failures early on) would shrink exactly the differences the agent must learn; the configs keep
the raw reward and rely on PPO's per-batch advantage normalisation. ``normalize.enabled`` turns
``VecNormalize`` on (observations and optionally rewards); the evaluation always reports the raw
cost and success from ``info``.

**Parallelism (2 cores).** The learner and every worker run single-threaded (``agents/__init__``
sets ``OMP_NUM_THREADS=1`` etc. before numpy/torch load and :func:`agents.envs.make_env` calls
``torch.set_num_threads(1)``; the learner calls it too). ``vec_env: subproc`` (``SubprocVecEnv``,
spawn) is the default because it measured faster with n_envs=2 and physics="model" on the shared
2-core machine (other jobs running): training MaskablePPO on ``WholeArmGraspDiscrete-v0`` for
4096 steps, DummyVecEnv 71 / 62 steps/s vs SubprocVecEnv 89 / 77 steps/s (two alternations);
stepping random masked actions (``env_method("action_masks")`` + ``step``, 15 s each),
DummyVecEnv 141 / 144 vs SubprocVecEnv 173 / 158 steps/s (Discrete id) and 144 / 128 vs
157 / 146 (Box id). The gain is well below 2x because a segment's solve time varies a lot
(7 ms median, 16 ms p90, 24 ms for one 2 s segment) and a synchronous step waits for the slower
worker; ``SubprocVecEnv`` also takes about 2.5 s to start. Use ``--set vec_env=dummy`` for tiny
runs and tests. Both give identical results for the same seed.

**Determinism.** ``set_random_seed(seed)`` (python, numpy, torch), the algorithm's ``seed``,
environment ``i`` and its action space seeded with ``seed + i``; the evaluation resets to fixed
tasks and acts deterministically, so the same model gives the same evaluation.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import torch
from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
from stable_baselines3.common.logger import configure
from stable_baselines3.common.utils import set_random_seed

from agents.callbacks import EpisodeCostCallback, RawCostEvalCallback
from agents.config import parse_overrides, resolve_config, split_config
from agents.envs import eval_task_seeds, make_eval_env, make_train_env
from wag_gym.evaluation.config import UsageError
from wag_gym.evaluation.sb3 import (
    ALGOS,
    canonical_id,
    get_algo,
    load_model,
    save_run,
    sibling_path,
    write_run_info,
)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr (exit status 2)."""

    def error(self, message: str):  # noqa: D102 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The command line (see the module docstring)."""
    parser = _Parser(prog="python -m agents.train", description=__doc__.split("\n\n")[0])
    parser.add_argument("--algo", required=True, help=f"one of: {', '.join(ALGOS)}")
    parser.add_argument("--env-id", required=True, help="e.g. WholeArmGraspDiscrete-v0")
    parser.add_argument("--timesteps", type=int, required=True, help="env steps (more on resume)")
    parser.add_argument("--n-envs", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--config", default=None, help="config file (default agents/configs/)")
    parser.add_argument("--out", default=None, help="output directory")
    parser.add_argument("--resume", default=None, help="checkpoint .zip to continue from")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args(argv)
    try:
        if args.timesteps < 1 or args.n_envs < 1:
            raise UsageError("--timesteps and --n-envs must be >= 1")
        if args.resume is not None and not Path(args.resume).is_file():
            raise UsageError(f"--resume {args.resume!r}: no such file")
        args.spec = get_algo(args.algo, args.env_id)
        args.config_dict = resolve_config(
            args.algo, args.env_id, args.config, parse_overrides(args.set)
        )
        args.settings, args.hyper = split_config(args.spec, args.config_dict)
        args.task_seeds = eval_task_seeds(args.env_id, args.settings)
    except UsageError as exc:
        parser.error(str(exc))
    return args


def main(argv: Sequence[str] | None = None) -> Path:
    """Train (see the module docstring); returns the output directory."""
    args = parse_args(argv)
    spec, settings, hyper = args.spec, args.settings, args.hyper
    env_id = canonical_id(args.env_id)
    suffix = "-resumed" if args.resume else ""
    out = Path(args.out or f"runs/{args.algo}-{env_id}-s{args.seed}{suffix}")
    config = {
        "algo": args.algo,
        "env_id": env_id,
        "seed": args.seed,
        "n_envs": args.n_envs,
        "timesteps": args.timesteps,
        "num_timesteps": None,  # filled in at the end
        "resumed_from": args.resume,
        **args.config_dict,
    }
    write_run_info(out, config)  # now too, so that a crashed run still says what it was

    # 1. Seeding and threads: one torch thread in the learner (workers: agents.envs.make_env).
    torch.set_num_threads(1)
    set_random_seed(args.seed)

    # 2. Environments: a separate evaluation env on held-out tasks, the vectorised training envs.
    eval_env = make_eval_env(env_id, settings)
    gamma = float(hyper.get("gamma", 0.99))
    stats = sibling_path(args.resume, "vecnormalize") if args.resume else None
    venv = make_train_env(env_id, args.n_envs, args.seed, settings, gamma, stats)

    # 3. The model: new from the config, or resumed from a checkpoint.
    if args.resume:
        model = load_model(spec, args.resume, env=venv)
        model.set_random_seed(args.seed)
    else:
        model = spec.cls(settings.policy, venv, seed=args.seed, device="cpu", verbose=0, **hyper)

    # 4. Logging and callbacks: CSV + TensorBoard, evaluation, checkpoints, progress bar.
    model.set_logger(configure(str(out), ["csv", "tensorboard"]))
    evaluation = RawCostEvalCallback(
        eval_env,
        args.task_seeds,
        eval_freq=max(settings.eval.freq // args.n_envs, 1),
        csv_path=out / "evaluations.csv",
        deterministic=settings.eval.deterministic,
    )
    callbacks = [EpisodeCostCallback(), evaluation]
    if settings.checkpoint.freq:
        callbacks.append(
            CheckpointCallback(
                save_freq=max(settings.checkpoint.freq // args.n_envs, 1),
                save_path=str(out / "checkpoints"),
                save_replay_buffer=settings.checkpoint.save_replay_buffer,
                save_vecnormalize=True,
            )
        )

    # 5. Train.
    model.learn(
        total_timesteps=args.timesteps,
        callback=CallbackList(callbacks),
        reset_num_timesteps=not args.resume,
        progress_bar=settings.progress_bar,  # SB3's own (tqdm + rich)
    )

    # 6. Save the final model, VecNormalize statistics, resolved config and versions.
    config["num_timesteps"] = int(model.num_timesteps)
    save_run(out, model, config, save_replay_buffer=settings.checkpoint.save_replay_buffer)
    venv.close()
    eval_env.close()
    last = {"success_rate": float("nan"), "mean_cost": float("nan"), **evaluation.last}
    print(
        f"{args.algo} {env_id}: {model.num_timesteps} steps; last evaluation: success rate "
        f"{last['success_rate']:.2f}, mean cost {last['mean_cost']:.2f}; saved to {out}"
    )
    return out


def cli() -> int:
    """The ``wag-train`` entry point: :func:`main` with exit status 0 on success."""
    main()
    return 0


if __name__ == "__main__":
    main()
