"""The speed benchmarks and the stress script run end to end on tiny budgets.

They print figures, never assert times: here only that each runs and reports consistent counts.
Each runs in its own process (the speed scripts pin themselves to one core).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run(*argv: str) -> subprocess.CompletedProcess:
    proc = subprocess.run(
        [sys.executable, *argv], capture_output=True, text=True, cwd=ROOT, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc


def test_env_speed_reports_its_episodes():
    out = _run("-m", "experiments.speed.env", "--episodes", "2", "--mask-episodes", "1")
    report = json.loads(out.stdout.strip().splitlines()[-1])
    assert report["model"]["episodes"] == 2 and report["pybullet"]["episodes"] == 2
    assert report["model"]["decisions"] >= 2 and report["action_masks"]["calls"] >= 1


def test_inverse_and_planner_speed_run():
    assert _run("-m", "experiments.speed.inverse", "--repeats", "1", "--reference-repeats", "1")
    out = _run("-m", "experiments.speed.planner", "--it-max", "1", "--seeds", "1")
    assert "it_max" in out.stdout


def test_decision_speed_reports_every_policy_and_its_ratio(tmp_path):
    from agents import PRETRAINED_DIR

    figures = tmp_path / "decisions.json"
    pair = ",".join(str(PRETRAINED_DIR / f"WholeArmGraspDexterous{m}Discrete-v0")
                    for m in ("", "Mismatch"))  # fmt: skip
    _run("-m", "experiments.speed.decisions", "--tasks", "1", "--planner-seeds", "0",
         "--it-max", "1", "--lookahead", "2", "--beam", "3:2", "--bound", "4:2", "4:2:1",
         "--ensemble", pair, "--json", str(figures))  # fmt: skip
    out = json.loads(figures.read_text())
    labels = {"warm-up (fixed-4)", "planner-1 seed 0"}
    for agent in ("shipped agent", f"ensemble ({pair.replace(',', ', ')})"):
        labels |= {agent, f"{agent} + lookahead 2", f"{agent} + lookahead 3 (top 2)",
                   f"{agent} + branch and bound 4 (top 2)",
                   f"{agent} + branch and bound 4 (top 2, improving 1)"}  # fmt: skip
    assert set(out["rows"]) == labels and out["tasks"] == [1]
    for row in out["rows"].values():
        assert row["ratio"] == out["planner_time"] / row["time"] and row["success"] in (0, 1)


def test_stress_script_runs_and_checks_its_target():
    out = _run("experiments/stress.py", "--resets", "4", "--cycles", "2", "--steps", "30")
    assert "resets" in out.stdout and "steps" in out.stdout
