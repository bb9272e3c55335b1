"""Train a Stable-Baselines3 / sb3-contrib agent on a WholeArmGrasp environment.

    python -m agents.train --algo maskable_ppo --env-id WholeArmGraspDiscrete-v0 \\
        --timesteps 20000 --n-envs 2 --seed 0 [--config FILE] [--out DIR] [--overwrite] \\
        [--resume CHECKPOINT.zip] [--set key=value ...]

Algorithms and the ids they fit: ``ppo``, ``a2c``, ``sac`` on a Box id
(``WholeArmGraspBox-v0``, ``WholeArmGraspRandomBox-v0``); ``dqn``, ``maskable_ppo`` on a Discrete
id (``WholeArmGraspDiscrete-v0``, ``WholeArmGraspRandomDiscrete-v0``); ``hybrid_ppo``
(:mod:`agents.hybrid`) on a parameterized id (``WholeArmGraspParam-v0``,
``WholeArmGraspDexterousParam-v0``) or a native one (``WholeArmGrasp-v0``, ...): the ``*_IDS``
lists of :mod:`wag_gym.evaluation.sb3`.

**Config.** Hyperparameters and run settings come from ``agents/configs/{algo}.yaml`` (or
``--config``): its ``default`` section, then the section of the env id, then every
``--set key=value`` (YAML values, dotted keys for nested settings: ``--set learning_rate=1e-3
--set eval.freq=1000 --set env_kwargs.task_pool=32``). See :mod:`agents.config` for the layout.

**Outputs** in ``--out`` (default ``runs/{algo}-{env id}-s{seed}``; with ``--resume``, a new
directory next to the source run, see *Resume*): ``progress.csv`` and TensorBoard events (SB3
logger), ``evaluations.csv`` (timesteps, wall_time_s, mean_cost, success_rate, mean_reward: the
raw executed torque cost of the successful episodes and the success from ``info``),
``best_model.zip``, ``checkpoints/``
(``rl_model_{n}_steps.zip`` with the ``VecNormalize`` statistics / replay buffer beside them),
``model.zip`` (+ ``vecnormalize.pkl``), ``config.yaml`` (the exact resolved config) and
``versions.json``. A run never writes into a non-empty directory: an existing run in ``--out``
is an error (exit status 2) unless ``--overwrite`` is given, which deletes it first (only a
directory holding a ``config.yaml``), so that two runs never mix in one ``evaluations.csv``.

**Hyperparameters** are checked before anything is built: each must have the type of the
algorithm's constructor annotation (a number for ``learning_rate``, an integer for ``n_steps``,
...) and lie in its range (:func:`agents.config.check_hyperparameters`); an error names
the key, the value and what was expected, on one line (exit status 2), as does an error of the
constructor itself.

**Interrupt.** Ctrl-C (SIGINT, ``KeyboardInterrupt``) stops the training, saves ``model.zip``
(+ ``vecnormalize.pkl``, and the replay buffer if asked) and a ``config.yaml`` with the steps
actually done (``num_timesteps``) and ``interrupted: true``, closes the environments (the
``SubprocVecEnv`` workers ignore SIGINT, see :func:`agents.envs.make_env`), prints one line on
stderr and exits with status 130. A second Ctrl-C during that final save is ignored.

**Resume.** ``--resume`` loads a checkpoint (or a final ``model.zip``) with the hyperparameters
saved in it, its ``VecNormalize`` statistics and replay buffer when present, and trains
``--timesteps`` *more* steps with ``reset_num_timesteps=False`` (the step count continues). The
run settings (env, evaluation, checkpoints) come from the config as usual. The checkpoint must
be a Stable-Baselines3 zip of the same algorithm as ``--algo`` (read from the zip's ``data``).
A resumed run always writes a new directory: by default ``{source run}-resumed`` next to the
source run (``-resumed-2``, ``-3``, ... when taken), where the source run is the checkpoint's
folder (``model.zip``) or the folder above its ``checkpoints/``; an ``--out`` that is or
contains the checkpoint's folder is refused. ``config.yaml`` records ``resumed_from`` (the
checkpoint's path) and ``resumed_from_num_timesteps`` (its step count).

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
import contextlib
import shutil
import signal
import sys
import threading
import typing
from collections.abc import Sequence
from pathlib import Path

from agents.config import check_hyperparameters, parse_overrides, resolve_config, split_config
from agents.runs import check_out, checkpoint_info, default_resume_out
from wag_gym.cli import UsageError
from wag_gym.evaluation.sb3 import ALGOS, canonical_id, get_algo

PROG = "python -m agents.train"
#: Exit status of an interrupted run (128 + SIGINT, as a shell reports it).
EXIT_INTERRUPTED = 130


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr (exit status 2)."""

    def error(self, message: str):  # noqa: D102 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The command line's parser; every option documented (``--help`` imports no torch)."""
    parser = _Parser(
        prog=PROG,
        description="Train a Stable-Baselines3 / sb3-contrib agent on a WholeArmGrasp "
        "environment (see the module docstring: configs, outputs, resume, interrupt).",
    )
    parser.add_argument(
        "--algo",
        required=True,
        help=f"algorithm: {', '.join(ALGOS)} (ppo, a2c, sac on a Box id; dqn, maskable_ppo on "
        "a Discrete id; hybrid_ppo on a parameterized or native id)",
    )
    parser.add_argument(
        "--env-id",
        required=True,
        help="environment id, e.g. WholeArmGraspDiscrete-v0 or WholeArmGraspRandomBox-v0",
    )
    parser.add_argument(
        "--timesteps",
        type=int,
        required=True,
        help="environment steps to train (more steps on top of the checkpoint's with --resume)",
    )
    parser.add_argument(
        "--n-envs", type=int, default=2, help="parallel training environments (default 2)"
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument(
        "--config",
        default=None,
        help="hyperparameter file (default agents/configs/{algo}.yaml): a 'default' section and "
        "one per env id",
    )
    parser.add_argument(
        "--out",
        default=None,
        help="output directory, new or empty (default runs/{algo}-{env id}-s{seed}; with "
        "--resume a new '-resumed' directory beside the source run)",
    )
    parser.add_argument(
        "--overwrite", action="store_true", help="delete an existing run in --out first"
    )
    parser.add_argument(
        "--resume",
        default=None,
        help="checkpoint .zip (or a run's model.zip) of the same algorithm to continue from",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a config value (YAML value, dotted key), e.g. learning_rate=1e-3 or "
        "eval.freq=1000; repeatable",
    )
    return parser


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The command line (see the module docstring), checked; creates ``--out``."""
    parser = build_parser()
    args = parser.parse_args(argv)
    from agents.envs import eval_task_seeds  # (torch: after --help has answered)

    try:
        if args.timesteps < 1 or args.n_envs < 1:
            raise UsageError("--timesteps and --n-envs must be >= 1")
        args.spec = get_algo(args.algo, args.env_id)
        args.resumed_steps = None
        if args.resume is not None:
            if not Path(args.resume).is_file():
                raise UsageError(f"--resume {args.resume!r}: no such file")
            algo, args.resumed_steps = checkpoint_info(args.resume)
            if algo != args.algo:
                raise UsageError(
                    f"--resume {args.resume!r} is a {algo or 'unknown algorithm'} checkpoint, "
                    f"not {args.algo} (--algo {args.algo})"
                )
        args.config_dict = resolve_config(
            args.algo, args.env_id, args.config, parse_overrides(args.set)
        )
        args.settings, args.hyper = split_config(args.spec, args.config_dict)
        check_hyperparameters(args.spec, args.hyper, args.n_envs)
        args.task_seeds = eval_task_seeds(args.env_id, args.settings)
        env_id = canonical_id(args.env_id)
        if args.out is None:
            args.out = (
                default_resume_out(args.resume)
                if args.resume
                else Path(f"runs/{args.algo}-{env_id}-s{args.seed}")
            )
        args.out = Path(args.out)
        args.out_created = check_out(args.out, args.overwrite, args.resume)
    except UsageError as exc:
        parser.error(str(exc))
    return args


@contextlib.contextmanager
def _sigint_ignored():
    """Ignore Ctrl-C inside the block (the final save), when in the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _fail(message: str) -> typing.NoReturn:
    sys.stderr.write(f"{PROG}: error: {message}\n")
    raise SystemExit(2)


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ")


def main(argv: Sequence[str] | None = None) -> Path:
    """Train (see the module docstring); returns the output directory.

    Raises:
        SystemExit: 2 for a bad command line or config (one line on stderr), 130 after an
            interrupt (the run saved, one line on stderr).
    """
    args = parse_args(argv)
    try:
        return _train(args)
    except KeyboardInterrupt:  # before the training loop: nothing worth saving
        sys.stderr.write(f"{PROG}: interrupted before training started; nothing saved\n")
        raise SystemExit(EXIT_INTERRUPTED) from None
    finally:
        if args.out_created and args.out.is_dir() and not any(args.out.iterdir()):
            args.out.rmdir()  # a run that failed before writing leaves no empty directory


def _train(args: argparse.Namespace) -> Path:
    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.utils import set_random_seed

    from agents.callbacks import EpisodeCostCallback, RawCostEvalCallback
    from agents.envs import close_quietly, make_eval_env, make_train_env
    from wag_gym.evaluation.sb3 import load_model, save_run, sibling_path, write_run_info

    spec, settings, hyper, out = args.spec, args.settings, args.hyper, args.out
    env_id = canonical_id(args.env_id)
    config = {
        "algo": args.algo,
        "env_id": env_id,
        "seed": args.seed,
        "n_envs": args.n_envs,
        "timesteps": args.timesteps,
        "num_timesteps": None,  # filled in at the end
        "interrupted": None,
        "resumed_from": args.resume,
        "resumed_from_num_timesteps": args.resumed_steps,
        **args.config_dict,
    }

    # 1. Seeding and threads: one torch thread in the learner (workers: agents.envs.make_env).
    torch.set_num_threads(1)
    set_random_seed(args.seed)

    venv = eval_env = None
    try:
        # 2. Environments: a separate evaluation env on held-out tasks, the vectorised training
        #    envs; 3. the model: new from the config, or resumed from a checkpoint.
        try:
            eval_env = make_eval_env(env_id, settings)
            gamma = float(hyper.get("gamma", 0.99))
            stats = sibling_path(args.resume, "vecnormalize") if args.resume else None
            venv = make_train_env(env_id, args.n_envs, args.seed, settings, gamma, stats)
        except (TypeError, ValueError) as exc:  # e.g. a bad env_kwargs value
            _fail(f"cannot make {env_id} with env_kwargs {settings.env_kwargs}: {_one_line(exc)}")
        if args.resume:
            try:
                model = load_model(spec, args.resume, env=venv)
            except Exception as exc:  # noqa: BLE001 - any failure to load is the input's
                _fail(f"cannot resume from {args.resume!r}: {_one_line(exc)}")
            model.set_random_seed(args.seed)
        else:
            try:
                model = spec.cls(
                    settings.policy, venv, seed=args.seed, device="cpu", verbose=0, **hyper
                )
            except (TypeError, ValueError, AssertionError, KeyError) as exc:
                _fail(f"cannot build {spec.cls.__name__} from the config: {_one_line(exc)}")

        # 4. The output directory: cleared with --overwrite (no mixing of two runs), and the
        #    config written now too, so that a crashed run still says what it was.
        if args.overwrite and any(out.iterdir()):
            shutil.rmtree(out)
            out.mkdir(parents=True)
        write_run_info(out, config)

        # 5. Logging and callbacks: CSV + TensorBoard, evaluation, checkpoints, progress bar.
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

        # 6. Train; Ctrl-C ends the training but not the run: it is saved below.
        interrupted = False
        try:
            model.learn(
                total_timesteps=args.timesteps,
                callback=CallbackList(callbacks),
                reset_num_timesteps=not args.resume,
                progress_bar=settings.progress_bar,  # SB3's own (tqdm + rich)
            )
        except KeyboardInterrupt:
            interrupted = True

        # 7. Save the final model, VecNormalize statistics, resolved config and versions.
        with _sigint_ignored():
            config["num_timesteps"] = int(model.num_timesteps)
            config["interrupted"] = interrupted
            save_run(out, model, config, save_replay_buffer=settings.checkpoint.save_replay_buffer)
            model.logger.close()
    finally:
        with _sigint_ignored():
            close_quietly(venv, eval_env)
    if interrupted:
        sys.stderr.write(
            f"{PROG}: interrupted after {model.num_timesteps} steps; saved {out / 'model.zip'} "
            f"and {out / 'config.yaml'}\n"
        )
        raise SystemExit(EXIT_INTERRUPTED)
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
