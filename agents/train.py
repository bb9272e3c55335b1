"""Train a Stable-Baselines3 / sb3-contrib agent on a WholeArmGrasp environment.

    python -m agents.train --algo maskable_ppo --env-id WholeArmGraspDiscrete-v0 \\
        --timesteps 20000 --n-envs 2 --seed 0 [--config FILE] [--out DIR] [--overwrite] \\
        [--resume CHECKPOINT.zip] [--set key=value ...]

Algorithms and the ids they fit: ``ppo``, ``a2c``, ``sac`` on a Box id
(``WholeArmGraspBox-v0``, ``WholeArmGraspRandomBox-v0``); ``dqn``, ``maskable_ppo`` on a Discrete
id (``WholeArmGraspDiscrete-v0``, ``WholeArmGraspRandomDiscrete-v0``).

**Config.** Hyperparameters and run settings come from ``agents/configs/{algo}.yaml`` (or
``--config``): its ``default`` section, then the section of the env id, then every
``--set key=value`` (YAML values, dotted keys for nested settings: ``--set learning_rate=1e-3
--set eval.freq=1000 --set env_kwargs.task_pool=32``). See :mod:`agents.common` for the layout.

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
...) and lie in its range (:data:`POSITIVE_INTS`, :data:`UNIT_INTERVAL`, ...); an error names
the key, the value and what was expected, on one line (exit status 2), as does an error of the
constructor itself.

**Interrupt.** Ctrl-C (SIGINT, ``KeyboardInterrupt``) stops the training, saves ``model.zip``
(+ ``vecnormalize.pkl``, and the replay buffer if asked) and a ``config.yaml`` with the steps
actually done (``num_timesteps``) and ``interrupted: true``, closes the environments (the
``SubprocVecEnv`` workers ignore SIGINT, see :func:`agents.common.make_env`), prints one line on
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
sets ``OMP_NUM_THREADS=1`` etc. before numpy/torch load and :func:`agents.common.make_env` calls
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
import inspect
import json
import math
import shutil
import signal
import sys
import tempfile
import threading
import types
import typing
import zipfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import torch
import yaml
from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
from stable_baselines3.common.logger import configure
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import SubprocVecEnv, VecNormalize

from agents.callbacks import EpisodeCostCallback, RawCostEvalCallback, TqdmCallback
from agents.common import (
    ALGOS,
    AlgoSpec,
    UsageError,
    canonical_id,
    eval_task_seeds,
    get_algo,
    load_model,
    make_eval_env,
    make_train_env,
    normalized,
    parse_overrides,
    resolve_config,
    save_run,
    sibling_path,
    split_config,
    write_run_info,
)

PROG = "python -m agents.train"
#: Exit status of an interrupted run (128 + SIGINT, as a shell reports it).
EXIT_INTERRUPTED = 130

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


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr (exit status 2)."""

    def error(self, message: str):  # noqa: D102 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


# ---------------------------------------------------------------------------- hyperparameters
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
        hyper: Its constructor arguments (from :func:`agents.common.split_config`).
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


# ---------------------------------------------------------------------------- checkpoints
def checkpoint_info(path: str | Path) -> tuple[str | None, int | None]:
    """The algorithm and step count of a Stable-Baselines3 zip, read from its ``data`` entry.

    The policy class tells MaskablePPO, DQN and SAC apart; PPO and A2C share
    ``ActorCriticPolicy`` and differ by PPO's ``clip_range``. When the zip does not tell, the
    ``algo`` of the run's ``config.yaml`` (beside the zip, or above its ``checkpoints/``) does.

    Returns:
        ``(algo, num_timesteps)``; ``algo`` None when neither source tells it.

    Raises:
        UsageError: if the file is not a Stable-Baselines3 zip.
    """
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, KeyError, OSError, ValueError):
        raise UsageError(
            f"--resume {str(path)!r} is not a Stable-Baselines3 model (a .zip with a 'data' entry)"
        ) from None
    if not isinstance(data, dict):
        raise UsageError(f"--resume {str(path)!r}: its 'data' entry is not an SB3 model's mapping")
    steps = data.get("num_timesteps")
    steps = int(steps) if isinstance(steps, int) else None
    policy = data.get("policy_class")
    module = str(policy.get("__module__", "")) if isinstance(policy, dict) else ""
    algo = None
    if "maskable" in module:
        algo = "maskable_ppo"
    elif module.startswith("stable_baselines3.dqn"):
        algo = "dqn"
    elif module.startswith("stable_baselines3.sac"):
        algo = "sac"
    elif module == "stable_baselines3.common.policies":
        algo = "ppo" if "clip_range" in data else "a2c"
    if algo is None:
        run = _source_run(path)
        config = run / "config.yaml" if run is not None else None
        if config is not None and config.is_file():
            with contextlib.suppress(Exception):
                algo = (yaml.safe_load(config.read_text()) or {}).get("algo")
    return algo, steps


def _source_run(checkpoint: Path) -> Path | None:
    """The run directory a checkpoint belongs to (``config.yaml`` beside it or above)."""
    folder = checkpoint.parent
    if folder.name == "checkpoints" and (folder.parent / "config.yaml").is_file():
        return folder.parent
    if (folder / "config.yaml").is_file():
        return folder
    return None


def default_resume_out(checkpoint: str | Path) -> Path:
    """A fresh directory for a run resumed from ``checkpoint``, never the checkpoint's own.

    ``{run}-resumed`` next to the source run (see :func:`_source_run`), or
    ``{zip without .zip}-resumed`` beside a zip outside a run; ``-resumed-2``, ``-resumed-3``,
    ... when that exists and is not empty.
    """
    checkpoint = Path(checkpoint)
    base = _source_run(checkpoint) or checkpoint.with_suffix("")
    out, n = base.with_name(f"{base.name}-resumed"), 2
    while _non_empty(out):
        out, n = base.with_name(f"{base.name}-resumed-{n}"), n + 1
    return out


def _non_empty(path: Path) -> bool:
    return path.exists() and (not path.is_dir() or any(path.iterdir()))


# ---------------------------------------------------------------------------- output directory
def check_out(out: Path, overwrite: bool, resume: str | None) -> bool:
    """Check that a run may write ``out`` (creating it); returns whether it was created.

    Raises:
        UsageError: when ``out`` is a file, holds a run and ``overwrite`` is false, is not a run
            and not empty (``overwrite`` only replaces a run), is or contains the current
            directory or the ``resume`` checkpoint's folder, or cannot be created or written.
    """
    where = f"--out {str(out)!r}"
    full = out.resolve()
    if resume is not None:
        source = Path(resume).resolve()
        if full == source.parent or full in source.parents:
            raise UsageError(
                f"{where} is the folder of the --resume checkpoint or contains it; a resumed run "
                f"writes a new directory (leave --out out for {str(default_resume_out(resume))!r})"
            )
    if full == Path.cwd().resolve() or full in Path.cwd().resolve().parents:
        raise UsageError(f"{where} is the current directory or above it; name a run directory")
    if out.exists() and not out.is_dir():
        raise UsageError(f"{where} exists and is not a directory")
    if _non_empty(out):
        if not overwrite:
            names = sorted(p.name for p in out.iterdir())
            listing = ", ".join(names[:4]) + (", ..." if len(names) > 4 else "")
            raise UsageError(
                f"{where} already holds a run ({listing}); pass --overwrite to replace it or "
                f"choose another --out"
            )
        if not (out / "config.yaml").is_file():
            raise UsageError(
                f"{where} is not empty and holds no config.yaml: --overwrite only replaces a "
                f"training run's directory"
            )
    created = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        raise UsageError(f"{where} cannot be written: {exc.strerror or exc}") from None
    return created


# ---------------------------------------------------------------------------- command line
def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The command line (see the module docstring), checked; creates ``--out``."""
    parser = _Parser(prog=PROG, description=__doc__.split("\n\n")[0])
    parser.add_argument("--algo", required=True, help=f"one of: {', '.join(ALGOS)}")
    parser.add_argument("--env-id", required=True, help="e.g. WholeArmGraspDiscrete-v0")
    parser.add_argument("--timesteps", type=int, required=True, help="env steps (more on resume)")
    parser.add_argument("--n-envs", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--config", default=None, help="config file (default agents/configs/)")
    parser.add_argument("--out", default=None, help="output directory (must be new or empty)")
    parser.add_argument(
        "--overwrite", action="store_true", help="delete an existing run in --out first"
    )
    parser.add_argument("--resume", default=None, help="checkpoint .zip to continue from")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args(argv)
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


# ---------------------------------------------------------------------------- running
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

    # 1. Seeding and threads: one torch thread in the learner (workers: agents.common.make_env).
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
            if isinstance(venv, VecNormalize):
                eval_env = normalized(eval_env, venv)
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
        if settings.progress_bar:
            callbacks.append(TqdmCallback())

        # 6. Train; Ctrl-C ends the training but not the run: it is saved below.
        interrupted = False
        try:
            model.learn(
                total_timesteps=args.timesteps,
                callback=CallbackList(callbacks),
                reset_num_timesteps=not args.resume,
            )
        except KeyboardInterrupt:
            interrupted = True

        # 7. Save the final model, VecNormalize statistics, resolved config and versions.
        with _sigint_ignored():
            for callback in callbacks:
                if isinstance(callback, TqdmCallback):
                    callback._on_training_end()  # close the bar before the last line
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


if __name__ == "__main__":
    main()
