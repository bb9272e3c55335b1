"""Benchmark of WholeArmGrasp-v0: decisions and episodes per second for both physics options.

    python -m experiments.speed.env [--episodes 30] [--seed 0] [--mask-episodes 20]
        [--mask-calls 50]
                                 [--masks-only]

Runs episodes of random *feasible* actions (a uniformly random mode among ``action_masks()`` and
a uniform switching fraction, seeded) on the default task, pinned to one core, with
``physics="model"`` (which is also the plans' own time of the PyBullet episodes: same seed, same
actions) and ``physics="pybullet"``. In the same run it times raw stepping of the same scene for
the same steps: every episode replayed open loop, ``setJointMotorControlArray`` with the recorded
applied torques and ``stepSimulation`` (Bullet's cost depends on the contacts, so the replay
reproduces the same motion; stepping an idle scene would understate it). Targets: a PyBullet
episode in at most 3x the raw stepping cost plus the plan's own time; at least 20 episodes per
second with ``physics="model"``. It also times ``action_masks()``, the maskable agents'
per-decision check of (22)-(28) and eq. 32 for every candidate mode: the median over
``--mask-calls`` calls at every decision state of ``--mask-episodes`` model episodes of random
feasible actions, on the default task and on the seeded tasks ``0, 1, ...`` of the randomized
family in turn (states with 2 and 3 contacts). Target: below 0.3 ms per call. ``--masks-only``
runs this part alone.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import gymnasium as gym
import numpy as np

import wag_gym  # noqa: F401  (registers the ids)


def _episodes(physics: str, n: int, seed: int) -> dict:
    env = gym.make("WholeArmGrasp-v0", physics=physics).unwrapped
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)  # warm-up: compile, grasp
    decisions = steps = 0
    sim_time = 0.0
    successes = 0
    torques = []
    t0 = time.perf_counter()
    for _ in range(n):
        env.reset(seed=seed)
        done = False
        while not done:
            valid = np.flatnonzero(env.action_masks())
            a = (int(rng.choice(valid)), np.array([rng.uniform()], dtype=np.float32))
            t_before = env.t
            _, _, done, _, info = env.step(a)
            decisions += 1
            if info["feasible"]:
                sim_time += env.t - t_before
            successes += info["is_success"]
        steps += int(round(env.t / env.task.dt))
        if physics == "pybullet":
            torques.append([s.execution.tau for s in env.segments])
    wall = time.perf_counter() - t0
    env.close()
    return {
        "episodes": n,
        "decisions": decisions,
        "wall_s": wall,
        "physics_steps": steps,
        "simulated_s": sim_time,
        "successes": successes,
        "torques": torques,
    }


def _mask_times(n: int, seed: int, calls: int) -> dict:
    """Time ``action_masks()`` at the decision states of ``n`` model episodes.

    Episode ``i`` runs the default task for even ``i`` and seeded task ``i // 2`` for odd ``i``,
    with random feasible actions. At each decision state ``action_masks()`` is called ``calls``
    times, each call timed alone.

    Returns:
        The median time per call [s] over all calls, per number of contacts at the state, and
        the counts of calls and states.
    """
    env = gym.make("WholeArmGrasp-v0", physics="model").unwrapped
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    env.action_masks()  # warm-up: compile
    times: dict[int, list[float]] = {}
    states = 0
    clock = time.perf_counter
    for i in range(n):
        env.reset(seed=seed, options=None if i % 2 == 0 else {"task_seed": i // 2})
        done = False
        while not done:
            per_state = times.setdefault(len(env.mode.contacts), [])
            for _ in range(calls):
                t0 = clock()
                mask = env.action_masks()
                per_state.append(clock() - t0)
            states += 1
            a = (int(rng.choice(np.flatnonzero(mask))), np.array([rng.uniform()], np.float32))
            _, _, done, _, _ = env.step(a)
    env.close()
    every = [t for v in times.values() for t in v]
    return {
        "episodes": n,
        "states": states,
        "calls": len(every),
        "median_s": float(np.median(every)),
        "median_s_by_contacts": {k: float(np.median(v)) for k, v in sorted(times.items())},
        "calls_by_contacts": {k: len(v) for k, v in sorted(times.items())},
    }


def _print_masks(masks: dict) -> None:
    by = ", ".join(
        f"{k} contacts {1e3 * v:.3f} ms ({masks['calls_by_contacts'][k]} calls)"
        for k, v in masks["median_s_by_contacts"].items()
    )
    print(
        f"action_masks()    {1e3 * masks['median_s']:7.3f} ms per call (median of "
        f"{masks['calls']} calls at {masks['states']} states of {masks['episodes']} episodes; "
        f"{by}) (target < 0.3 ms)"
    )


def _raw_stepping(torques: list) -> tuple[float, int]:
    """Replay every episode's applied torques open loop; returns (wall time, steps)."""
    import pybullet

    from wag_gym.grasp import initial_grasp
    from wag_gym.sim.scene import GraspScene
    from wag_gym.task import DEFAULT_TASK

    scene = GraspScene(DEFAULT_TASK)
    theta0 = initial_grasp(DEFAULT_TASK).theta
    bc = scene.client
    motor, step = bc.setJointMotorControlArray, bc.stepSimulation
    hand, joints, mode = scene.hand_id, [0, 1, 2, 3], pybullet.TORQUE_CONTROL
    wall, steps = 0.0, 0
    for episode in torques:
        scene.reset(DEFAULT_TASK.q_start, theta0)
        rows = [row for seg in episode for row in seg.tolist()]
        t0 = time.perf_counter()
        for forces in rows:
            motor(hand, joints, mode, forces=forces)
            step()
        wall += time.perf_counter() - t0
        steps += len(rows)
    scene.close()
    return wall, steps


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(
        prog="python -m experiments.speed.env", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--episodes", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--mask-episodes", type=int, default=20)
    parser.add_argument("--mask-calls", type=int, default=50)
    parser.add_argument("--masks-only", action="store_true", help="time action_masks() alone")
    args = parser.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    machine = f"{platform.machine()}, {os.cpu_count()} cores, python {platform.python_version()}"
    masks = _mask_times(args.mask_episodes, args.seed, args.mask_calls)
    if args.masks_only:
        _print_masks(masks)
        report = {"machine": machine, "action_masks": masks}
        print(json.dumps(report))
        return report
    model = _episodes("model", args.episodes, args.seed)
    bullet = _episodes("pybullet", args.episodes, args.seed)
    raw, raw_steps = _raw_stepping(bullet.pop("torques"))
    model.pop("torques")
    # the plans of the PyBullet episodes alone = the model episodes (same seed, same actions)
    plan = model["wall_s"]
    report = {
        "machine": machine,
        "model": model,
        "pybullet": bullet,
        "model_episodes_per_s": model["episodes"] / model["wall_s"],
        "model_decisions_per_s": model["decisions"] / model["wall_s"],
        "model_sim_s_per_wall_s": model["simulated_s"] / model["wall_s"],
        "pybullet_episodes_per_s": bullet["episodes"] / bullet["wall_s"],
        "pybullet_decisions_per_s": bullet["decisions"] / bullet["wall_s"],
        "pybullet_sim_s_per_wall_s": bullet["simulated_s"] / bullet["wall_s"],
        "raw_stepping_s": raw,
        "raw_steps": raw_steps,
        "pybullet_over_raw_plus_plan": bullet["wall_s"] / (raw + plan),
        "pybullet_minus_plan_over_raw": (bullet["wall_s"] - plan) / raw,
        "action_masks": masks,
    }
    print(
        f"physics=model     {report['model_episodes_per_s']:7.1f} episodes/s "
        f"{report['model_decisions_per_s']:7.1f} decisions/s "
        f"{report['model_sim_s_per_wall_s']:6.1f} simulated s per wall s "
        f"(target >= 20 episodes/s)"
    )
    print(
        f"physics=pybullet  {report['pybullet_episodes_per_s']:7.1f} episodes/s "
        f"{report['pybullet_decisions_per_s']:7.1f} decisions/s "
        f"{report['pybullet_sim_s_per_wall_s']:6.1f} simulated s per wall s"
    )
    print(
        f"raw stepping, the same {raw_steps} steps replayed: {raw:.3f} s; "
        f"PyBullet episodes took {bullet['wall_s']:.3f} s = "
        f"{report['pybullet_minus_plan_over_raw']:.2f} x raw + the plans' {plan:.3f} s "
        f"(target <= 3 x raw + plans)"
    )
    _print_masks(masks)
    print(json.dumps(report))
    return report


if __name__ == "__main__":
    main()
