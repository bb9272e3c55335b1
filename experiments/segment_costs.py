"""Executed against planned cost, segment by segment, open loop against closed loop.

    python -m experiments.segment_costs [--config experiments/configs/segment_costs.yaml]
        [--out results/segment_costs] [--quick]

Without mismatch, on the paper's task, the closed loop (each segment planned from PyBullet's
measured state, ``feedback="closed"``) costs a few per cent less than the open loop (each
segment planned from the model's own end state): ``results/closed_loop_contact``. This script
shows where the difference lies. Per policy of the config and per feedback, one episode in
PyBullet with the config's executor settings; per segment, the torque cost PyBullet applied
(eq. 31, :class:`~wag_gym.sim.executor.ExecutionResult`), the part of it in the segment's
first ``window`` seconds (the transient after a switch) and the segment's planned cost (the
model's), with the largest applied torque and the smallest singular value of the mode's contact
rows ``J_A`` at the executed states (where the feedback's joint motions lose their conditioning:
``ExecutionSettings.feedback_damping``). A config may name a task (``task_seed``) and a
mismatch draw (``env_seed``; default: the paper's task, unseeded), and a policy entry its own
``execution_settings`` (default: the config's), so that one episode can be compared across
executors. Outputs in ``--out``: ``table.md`` and ``summary.json``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from experiments import CONFIG_DIR, study_main

__all__ = ["segment_costs", "run", "main"]

DEFAULT_CONFIG = CONFIG_DIR / "segment_costs.yaml"
CONFIG_KEYS = (
    "env", "execution_settings", "feedbacks", "window", "policies", "task_seed", "env_seed",
)  # fmt: skip


def smallest_singular_value(task, plan, execution) -> float:
    """The smallest singular value [m/rad] of the plan's mode's contact rows ``J_A`` (eq. 15,
    18) over the executed states of one segment (the mode of the plan instant at each time)."""
    from wag_gym.mechanics.assembly import constraint_rows
    from wag_gym.mechanics.contact import N_FIELDS, contact_kinematics
    from wag_gym.modes import NONE, ContactMode

    p = task.packed()
    C = np.zeros((4, N_FIELDS))
    index = np.clip(np.searchsorted(plan.t, execution.t - 1e-12), 0, len(plan.t) - 1)
    smallest = np.inf
    for i, j in enumerate(index):
        codes = ContactMode(plan.modes[j]).codes
        q, q_dot = execution.q[i], execution.q_dot[i]
        theta, theta_dot = execution.theta[i], execution.theta_dot[i]
        for k in range(4):
            if codes[k] != NONE:
                contact_kinematics(p, q, q_dot, theta, theta_dot, k, C[k])
        _, JA, *_ = constraint_rows(codes, C)
        if JA.shape[0]:
            smallest = min(smallest, float(np.linalg.svd(JA, compute_uv=False).min()))
    return smallest


def segment_costs(policy, env_id: str, feedback: str, execution_settings: dict,
                  window: float, task_seed: int | None = None,
                  env_seed: int | None = None) -> dict:  # fmt: skip
    """One PyBullet episode of ``policy``, its costs per segment.

    Args:
        task_seed: The task (None: the paper's).
        env_seed: The reset seed (a mismatch env's plant draw; None: unseeded).

    Returns:
        ``success``, the episode's executed and planned cost, and per segment ``executed``,
        ``first`` (the executed cost of its first ``window`` seconds), ``planned``,
        ``max_torque`` (the largest applied joint torque [N m]) and ``min_singular``
        (:func:`smallest_singular_value`).
    """
    import gymnasium as gym

    import wag_gym  # noqa: F401  (registers the ids)

    env = gym.make(env_id, physics="pybullet", feedback=feedback,
                   execution_settings=execution_settings)  # fmt: skip
    try:
        options = None if task_seed is None else {"task_seed": task_seed}
        obs, _ = env.reset(seed=env_seed, options=options)
        native = env.unwrapped
        policy.reset(native)
        done, info = False, {}
        while not done:
            obs, _, terminated, truncated, info = env.step(policy.act(obs, native))
            done = terminated or truncated
        dt = native.task.dt
        steps = int(round(window / dt))
        rows = []
        for seg in native.segments:
            if seg.execution is None:  # a segment the model refused: nothing was executed
                continue
            per_step = np.sum(seg.execution.tau**2, axis=1) * dt
            rows.append({"executed": float(per_step.sum()), "first": float(per_step[:steps].sum()),
                         "planned": float(seg.plan.cost),
                         "max_torque": float(np.abs(seg.execution.tau).max(initial=0.0)),
                         "min_singular": smallest_singular_value(native.task, seg.plan,
                                                                 seg.execution)})  # fmt: skip
    finally:
        env.close()
    return {
        "success": bool(info.get("is_success", False)),
        "executed": sum(r["executed"] for r in rows),
        "planned": sum(r["planned"] for r in rows),
        "segments": rows,
    }


def run(cfg: dict, out: Path, command: str) -> dict:
    """Every policy under every feedback; writes the outputs."""
    from baselines.policies import make_policy
    from experiments.provenance import study_provenance

    start = time.perf_counter()
    episodes = {}
    for entry in cfg["policies"]:
        for feedback in cfg["feedbacks"]:
            policy = make_policy(entry["kind"], **entry.get("params", {}))
            settings = entry.get("execution_settings", cfg["execution_settings"])
            episodes[f"{entry['name']}|{feedback}"] = segment_costs(
                policy, cfg["env"], feedback, settings, cfg["window"], cfg.get("task_seed"),
                cfg.get("env_seed"),
            )  # fmt: skip
    summary = {
        **study_provenance(command, cfg, CONFIG_KEYS),
        "wall_time": time.perf_counter() - start,
        "episodes": episodes,
    }
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    (out / "table.md").write_text(_table(summary))
    return summary


def _table(s: dict) -> str:
    m, w = s["machine"], s["settings"]["window"]
    task_seed, env_seed = s["settings"].get("task_seed"), s["settings"].get("env_seed")
    task = "the default task" if task_seed is None else f"task {task_seed}"
    task += "" if env_seed is None else f", reset seed {env_seed}"
    lines = [
        "# Executed against planned cost per segment",
        "",
        f"`{s['command']}` at commit {m['commit']}, {s['finished']} UTC, on {m['platform']} "
        f"({m['processor']}, {m['cpus']} CPUs, one process); wall time {s['wall_time']:.0f} s. "
        f"Config `{s['config']}` (SHA-256 {s['config_sha256'][:12]}): env {s['settings']['env']}, "
        f"{task}, PyBullet, execution settings {s['settings']['execution_settings']} (unless a "
        "policy names its own).",
        "",
        "Per segment: the executed cost (eq. 31, the torques PyBullet applied) minus the "
        f"segment's planned cost, and in brackets the executed cost of its first {w * 1e3:.0f} "
        "ms (the transient after the switch); the largest applied joint torque; the smallest "
        "singular value of the mode's contact rows J_A at the executed states.",
        "",
        "| policy | feedback | success | executed | planned | executed - planned, per segment "
        "| largest torque [N m], per segment | smallest singular value of J_A [m/rad], per "
        "segment |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for key, e in s["episodes"].items():
        name, feedback = key.split("|")
        per = ", ".join(f"{r['executed'] - r['planned']:+.2f} ({r['first']:.2f})"
                        for r in e["segments"])  # fmt: skip
        torques = ", ".join(f"{r['max_torque']:.1f}" for r in e["segments"])
        singular = ", ".join(f"{r['min_singular']:.2g}" for r in e["segments"])
        lines.append(f"| {name} | {feedback} | {'yes' if e['success'] else 'no'} | "
                     f"{e['executed']:.2f} | {e['planned']:.2f} | {per} | {torques} "
                     f"| {singular} |")  # fmt: skip
    return "\n".join(lines) + "\n"


@study_main
def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status."""
    from experiments import experiment_parser, study_command
    from wag_gym.cli import writable_dir
    from wag_gym.evaluation.config import UsageError, load_config

    parser = experiment_parser("segment_costs", __doc__, DEFAULT_CONFIG, "results/segment_costs")
    args = parser.parse_args(argv)
    cfg = load_config(args.config, CONFIG_KEYS, args.quick)
    if not set(cfg["feedbacks"]) <= {"open", "closed", "fallback"}:
        raise UsageError(f"feedbacks must be open, closed or fallback, got {cfg['feedbacks']!r}")
    out = writable_dir(args.out)
    command = study_command("segment_costs", args, cfg, DEFAULT_CONFIG)
    s = run(cfg, out, command)
    print(f"wrote {out}/table.md ({s['wall_time']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
