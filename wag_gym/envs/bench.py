"""Benchmark of WholeArmGrasp-v0: decisions and episodes per second for both physics options.

    python -m wag_gym.envs.bench [--episodes 30] [--seed 0]

Runs episodes of random *feasible* actions (a uniformly random mode among ``action_masks()`` and
a uniform switching fraction, seeded) on the default task, pinned to one core, with
``physics="model"`` (which is also the plans' own time of the PyBullet episodes: same seed, same
actions) and ``physics="pybullet"``. In the same run it times raw stepping of the same scene for
the same steps: every episode replayed open loop, ``setJointMotorControlArray`` with the recorded
applied torques and ``stepSimulation`` (Bullet's cost depends on the contacts, so the replay
reproduces the same motion; stepping an idle scene would understate it). Targets: a PyBullet
episode in at most 3x the raw stepping cost plus the plan's own time; at least 20 episodes per
second with ``physics="model"``.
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
        prog="python -m wag_gym.envs.bench", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--episodes", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    model = _episodes("model", args.episodes, args.seed)
    bullet = _episodes("pybullet", args.episodes, args.seed)
    raw, raw_steps = _raw_stepping(bullet.pop("torques"))
    model.pop("torques")
    # the plans of the PyBullet episodes alone = the model episodes (same seed, same actions)
    plan = model["wall_s"]
    report = {
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, "
        f"python {platform.python_version()}",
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
    print(json.dumps(report))
    return report


if __name__ == "__main__":
    main()
