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
model's). Outputs in ``--out``: ``table.md`` and ``summary.json``.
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
CONFIG_KEYS = ("env", "execution_settings", "feedbacks", "window", "policies")


def segment_costs(policy, env_id: str, feedback: str, execution_settings: dict,
                  window: float) -> dict:  # fmt: skip
    """One PyBullet episode of ``policy`` on the default task, its costs per segment.

    Returns:
        ``success``, the episode's executed and planned cost, and per segment ``executed``,
        ``first`` (the executed cost of its first ``window`` seconds) and ``planned``.
    """
    import gymnasium as gym

    import wag_gym  # noqa: F401  (registers the ids)

    env = gym.make(env_id, physics="pybullet", feedback=feedback,
                   execution_settings=execution_settings)  # fmt: skip
    try:
        obs, _ = env.reset()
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
                         "planned": float(seg.plan.cost)})  # fmt: skip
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
            episodes[f"{entry['name']}|{feedback}"] = segment_costs(
                policy, cfg["env"], feedback, cfg["execution_settings"], cfg["window"]
            )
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
    lines = [
        "# Executed against planned cost per segment, open loop against closed loop",
        "",
        f"`{s['command']}` at commit {m['commit']}, {s['finished']} UTC, on {m['platform']} "
        f"({m['processor']}, {m['cpus']} CPUs, one process); wall time {s['wall_time']:.0f} s. "
        f"Config `{s['config']}` (SHA-256 {s['config_sha256'][:12]}): env {s['settings']['env']}, "
        f"the default task, PyBullet, execution settings {s['settings']['execution_settings']}.",
        "",
        "Per segment: the executed cost (eq. 31, the torques PyBullet applied) minus the "
        f"segment's planned cost, and in brackets the executed cost of its first {w * 1e3:.0f} "
        "ms (the transient after the switch).",
        "",
        "| policy | feedback | success | executed | planned | executed - planned, per segment |",
        "|---|---|---|---|---|---|",
    ]
    for key, e in s["episodes"].items():
        name, feedback = key.split("|")
        per = ", ".join(f"{r['executed'] - r['planned']:+.2f} ({r['first']:.2f})"
                        for r in e["segments"])  # fmt: skip
        lines.append(f"| {name} | {feedback} | {'yes' if e['success'] else 'no'} | "
                     f"{e['executed']:.2f} | {e['planned']:.2f} | {per} |")  # fmt: skip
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
