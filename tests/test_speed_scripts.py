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


def test_ranking_speed_compares_the_stacked_pass_with_the_torch_passes():
    out = _run("-m", "experiments.speed.ranking", "--tasks", "1", "--calls", "2",
               "--repeats", "1", "--lookahead", "3")  # fmt: skip
    assert "times); largest difference" in out.stdout
    assert "plans differ on 0 of 1 tasks []" in out.stdout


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
    rows = out["rows"]  # the segments solved: none alone, within the budget with a search
    assert rows["shipped agent"]["segments"] == 0 and rows["planner-1 seed 0"]["segments"] >= 1
    assert 1 <= rows["shipped agent + lookahead 2"]["segments"] <= 2


def test_stress_script_runs_and_checks_its_target():
    out = _run("experiments/stress.py", "--resets", "4", "--cycles", "2", "--steps", "30")
    assert "resets" in out.stdout and "steps" in out.stdout


def _tradeoff_inputs(tmp_path: Path, label: str = "agent + bound") -> Path:
    """A benchmark summary with the planner, a fast agent and a cheap one, a timing file, and
    the config joining them."""

    def row(success: float, cost: float | None) -> dict:
        return {"tasks": {"success_rate": success, "cost_ratio_to_reference": cost}}

    summary = {"meta": {"machine": {"commit": "abc1234"}},
               "policies": {"planner-10": row(0.96, 1.10), "fast": row(0.93, 1.04),
                            "cheap": row(0.96, 1.02)}}  # fmt: skip
    timing = {"command": "python -m experiments.speed.decisions", "machine": {"commit": "abc1234"},
              "planner_time": 4.0, "rows": {"agent + beam": {"time": 0.02, "ratio": 200.0},
                                            label: {"time": 0.2, "ratio": 20.0}}}  # fmt: skip
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    (tmp_path / "timing.json").write_text(json.dumps(timing))
    config = tmp_path / "tradeoff.yaml"
    config.write_text(
        f"benchmark: {tmp_path / 'summary.json'}\ntask_set: tasks\nplanner: planner-10\n"
        f"timings: {{t: {tmp_path / 'timing.json'}}}\npoints:\n"
        "  - {policy: fast, timing: t, label: agent + beam, family: a, search: beam}\n"
        "  - {policy: cheap, timing: t, label: agent + bound, family: a, search: bound}\n"
    )
    return config


def test_the_tradeoff_figure_marks_which_targets_each_point_meets(tmp_path):
    from experiments.speed import tradeoff

    config = _tradeoff_inputs(tmp_path)
    assert tradeoff.main(["--config", str(config), "--out", str(tmp_path / "out")]) == 0
    table = (tmp_path / "out" / "tradeoff.md").read_text()
    assert "| fast | 93% | 1.040 | 20.0 ms | 200× | success, cost, time |" in table
    assert "| cheap | 96% | 1.020 | 200.0 ms | 20× | success, cost |" in table
    assert "Every target met by: fast." in table and "(commit abc1234" in table
    assert (tmp_path / "out" / "tradeoff.png").stat().st_size > 10_000


def test_the_tradeoff_script_names_what_it_cannot_join(tmp_path, capsys):
    from experiments.speed import tradeoff

    config = _tradeoff_inputs(tmp_path, label="renamed row")
    out = ["--config", str(config), "--out", str(tmp_path / "out")]
    assert tradeoff.main(out) == 2
    assert "has no row 'agent + bound' (point 'cheap')" in capsys.readouterr().err
    text = config.read_text()
    config.write_text(text.replace("timing: t, label: agent + beam", "timing: u, label: x"))
    assert tradeoff.main(out) == 2
    assert "point 'fast' names timing 'u'; the timings are ['t']" in capsys.readouterr().err
    config.write_text(text.replace("policy: fast", "policy: slow"))
    assert tradeoff.main(out) == 2
    assert "summary.json has no policy 'slow'" in capsys.readouterr().err
    assert not (tmp_path / "out" / "tradeoff.md").exists()
