"""Stress run: memory of many PyBullet resets, make/close cycles and model-physics steps.

    python experiments/stress.py                      # the full run (about 10 minutes)
    python experiments/stress.py --resets 300 --cycles 20 --steps 1000   # a quick look

Three phases, each printing the resident set size (RSS, from ``/proc/self/statm``) every
``--every`` iterations:

1. **resets**: one ``gymnasium.make("WholeArmGrasp-v0")`` (PyBullet physics, the default), reset
   ``--resets`` times (each reset rebuilds the PyBullet world).
2. **cycles**: ``--cycles`` times make, reset, one step with a random valid action, close.
3. **steps**: ``--steps`` model-physics steps (``physics="model"``) spread over every registered
   id (:data:`wag_gym.envs.ENV_IDS`), random valid actions, a reset whenever an episode ends.
   The random-family ids draw from a pool of ``--task-pool`` tasks (as the training configs do;
   0: a fresh task at every reset, which is slow: each draw derives its initial grasp).

An action is valid when its mode is marked by ``env.unwrapped.action_masks()``; it is built for
the id's action space (``Discrete``, ``Box`` scores, native or parameterized ``Tuple``). Only the
public API is used: the registered ids, the action spaces and ``action_masks``.

At the end, for each phase, the growth of RSS after the first ``--warmup`` fraction of the
iterations (caches filling, allocator warm-up), as a least-squares slope per 1,000 iterations.
The run fails (exit status 1) when the resets grow by more than ``--target-mb`` (2 MB) per
1,000 resets. Bad options exit with status 2 and one line on stderr.
"""

from __future__ import annotations

import argparse
import gc
import os
import sys
import time
from collections.abc import Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

import wag_gym  # noqa: F401  (registers the ids)
from wag_gym.cli import integer_at_least
from wag_gym.envs import ENV_IDS

_PAGE = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096


def rss_mb() -> float:
    """The process's resident set size [MB] (Linux ``/proc/self/statm``)."""
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * _PAGE / 2**20


def random_valid_action(env: gym.Env, rng: np.random.Generator):
    """A random action whose mode ``env.unwrapped.action_masks()`` allows.

    Args:
        env: An environment of a registered id.
        rng: The random generator.

    Returns:
        An element of ``env.action_space``.
    """
    mask = np.asarray(env.unwrapped.action_masks(), dtype=bool)
    choice = int(rng.choice(np.flatnonzero(mask)))
    u = float(rng.uniform())
    space = env.action_space
    if isinstance(space, spaces.Discrete):  # mode x switching-time bin, masked per index
        return choice
    if isinstance(space, spaces.Box):  # mode scores (argmax) and the switching fraction
        action = -np.ones(space.shape, dtype=np.float32)
        action[choice] = 1.0
        action[-1] = 2.0 * u - 1.0
        return action
    if isinstance(space, spaces.Tuple) and isinstance(space[1], (spaces.Box, spaces.Tuple)):
        per_mode = isinstance(space[1], spaces.Tuple)  # parameterized, else native
        params = np.zeros((space[1][0] if per_mode else space[1]).shape, dtype=np.float32)
        params[0] = u  # the switching fraction; null_motion (redundancy=True) 0
        return choice, tuple(params.copy() for _ in space[1]) if per_mode else params
    raise TypeError(f"no valid-action rule for the action space {space}")


class Tracker:
    """RSS samples of one phase, printed as they come.

    Args:
        name: The phase's name.
        unit: What one iteration is (for the printout).
        every: Sample every ``every`` iterations.

    Attributes:
        wall_time: Seconds from the start of the phase to the last sample.
    """

    def __init__(self, name: str, unit: str, every: int) -> None:
        self.name, self.unit, self.every = name, unit, every
        self.counts: list[int] = []
        self.rss: list[float] = []
        self.t0 = time.perf_counter()
        self.wall_time = 0.0
        self.sample(0)

    def sample(self, count: int, force: bool = False) -> None:
        """Record (and print) RSS after ``count`` iterations, every ``every`` of them."""
        if (count % self.every and not force) or (self.counts and self.counts[-1] == count):
            return
        gc.collect()
        self.counts.append(count)
        self.rss.append(rss_mb())
        elapsed = self.wall_time = time.perf_counter() - self.t0
        print(
            f"[{self.name}] {count:6d} {self.unit}: RSS {self.rss[-1]:7.1f} MB  ({elapsed:6.1f} s)",
            flush=True,
        )

    def growth_per_1000(self, warmup: float) -> tuple[float, int]:
        """Least-squares RSS slope [MB per 1,000 iterations] after the warm-up fraction.

        Returns:
            ``(slope, first iteration used)``; NaN with fewer than 3 samples after warm-up.
        """
        counts, rss = np.array(self.counts, dtype=float), np.array(self.rss)
        start = warmup * counts[-1]
        keep = counts >= start
        if keep.sum() < 3:
            return float("nan"), int(start)
        slope = np.polyfit(counts[keep], rss[keep], 1)[0]
        return float(1000.0 * slope), int(counts[keep][0])


def run_resets(n: int, every: int, rng: np.random.Generator) -> Tracker:
    """Phase 1: ``n`` resets of one PyBullet environment."""
    env = gym.make("WholeArmGrasp-v0")
    env.reset(seed=0)
    track = Tracker("resets", "resets", every)
    for i in range(1, n + 1):
        env.reset(seed=int(rng.integers(2**31)))
        track.sample(i, force=i == n)
    env.close()
    return track


def run_cycles(n: int, every: int, rng: np.random.Generator) -> Tracker:
    """Phase 2: ``n`` make / reset / step (random valid action) / close cycles, PyBullet."""
    track = Tracker("cycles", "cycles", every)
    for i in range(1, n + 1):
        env = gym.make("WholeArmGrasp-v0")
        env.reset(seed=int(rng.integers(2**31)))
        env.step(random_valid_action(env, rng))
        env.close()
        track.sample(i, force=i == n)
    return track


def run_steps(n: int, every: int, task_pool: int, rng: np.random.Generator) -> Tracker:
    """Phase 3: ``n`` model-physics steps over every registered id, in turn by episode."""
    envs = []
    for env_id in ENV_IDS:
        kwargs = {"physics": "model"}
        if "Random" in env_id and task_pool:
            kwargs["task_pool"] = task_pool
        envs.append(gym.make(env_id, **kwargs))
    for k, env in enumerate(envs):
        env.reset(seed=k)
    track = Tracker("steps", "steps", every)
    episodes = np.zeros(len(envs), dtype=int)
    k = 0
    for i in range(1, n + 1):
        env = envs[k]
        _, _, terminated, truncated, _ = env.step(random_valid_action(env, rng))
        if terminated or truncated:
            env.reset(seed=int(rng.integers(2**31)))
            episodes[k] += 1
            k = (k + 1) % len(envs)  # the next id, one episode each in turn
        track.sample(i, force=i == n)
    for env in envs:
        env.close()
    print(
        "[steps] episodes per id: " + ", ".join(f"{e}={m}" for e, m in zip(ENV_IDS, episodes)),
        flush=True,
    )
    return track


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line on stderr, exit status 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def _fraction(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not 0.0 <= value < 1.0:
        raise argparse.ArgumentTypeError(f"expected a fraction in [0, 1), got {value}")
    return value


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {value}")
    return value


def main(argv: Sequence[str] | None = None) -> int:
    """Run the phases (see the module docstring); returns the exit status."""
    parser = _Parser(prog="python experiments/stress.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--resets", type=integer_at_least(0), default=2000, help="PyBullet resets")
    parser.add_argument(
        "--cycles", type=integer_at_least(0), default=200, help="make/reset/step/close"
    )
    parser.add_argument(
        "--steps", type=integer_at_least(0), default=20_000, help="model-physics steps"
    )
    parser.add_argument(
        "--every", type=integer_at_least(1), default=100, help="iterations per sample"
    )
    parser.add_argument("--warmup", type=_fraction, default=0.25, help="fraction left out")
    parser.add_argument(
        "--task-pool", type=integer_at_least(0), default=64, help="random ids' pool"
    )
    parser.add_argument("--target-mb", type=_positive, default=2.0, help="MB per 1,000 resets")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    print(f"start: RSS {rss_mb():.1f} MB", flush=True)
    phases = []
    if args.resets:
        phases.append(("resets", run_resets(args.resets, args.every, rng)))
    if args.cycles:
        every = max(1, min(args.every, args.cycles // 10))
        phases.append(("cycles", run_cycles(args.cycles, every, rng)))
    if args.steps:
        phases.append(("steps", run_steps(args.steps, args.every, args.task_pool, rng)))
    print(f"\nsummary (growth after the first {args.warmup:.0%} of each phase):")
    status = 0
    for name, track in phases:
        slope, start = track.growth_per_1000(args.warmup)
        line = (
            f"  {name:7s} {track.counts[-1]:6d} {track.unit}: RSS {track.rss[0]:.1f} -> "
            f"{track.rss[-1]:.1f} MB in {track.wall_time:.0f} s; from {start} on "
            f"{slope:+.2f} MB per 1,000 {track.unit}"
        )
        if name == "resets":
            ok = not slope > args.target_mb  # NaN (too few samples) is no verdict
            line += f" (target <= {args.target_mb:g}: {'ok' if ok else 'FAIL'})"
            status = status or (0 if ok else 1)
        print(line)
    print(f"wall time {time.perf_counter() - t0:.0f} s")
    return status


if __name__ == "__main__":
    sys.exit(main())
