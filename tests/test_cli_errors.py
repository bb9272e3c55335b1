"""Every command line answers bad arguments with one line on stderr and exit status 2.

The cases are the bad values a user types: unknown options, malformed numbers, missing or
malformed files, unwritable output directories. Each CLI's ``main`` runs in-process (a traceback
would fail the test as an exception); one subprocess per CLI checks the real exit status and
that nothing but the one line reaches stderr.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from agents import train, zoo
from experiments import benchmark, evaluate, paper, run_planner
from wag_gym import plan

ROOT = Path(__file__).resolve().parents[1]
UNWRITABLE = "/proc/wag_gym_out"  # no directory can be made there, even as root


@pytest.fixture(scope="module")
def bad_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    (d / "broken.yaml").write_text("mu: [0.2,\n")
    (d / "list.yaml").write_text("- 1\n- 2\n")
    (d / "unknown.yaml").write_text("friction: 0.3\n")
    (d / "negative.yaml").write_text("mu: -0.2\n")
    (d / "policies.yaml").write_text("policies: [{kind: teleport}]\n")
    (d / "not_a_run").mkdir()
    (d / "not_a_zip.zip").write_text("not a zip")
    run = d / "run_without_env_id"  # a run directory whose config.yaml lacks env_id
    run.mkdir()
    (run / "model.zip").write_text("")
    (run / "config.yaml").write_text("algo: ppo\nseed: 0\n")
    return d


CASES = {
    "plan": (
        plan.main,
        [
            [],
            ["--modes", "-R-X"],
            ["--modes", "-R-R,-R-S", "--switch-times", "1.0,x"],
            ["--modes", "-R-R,-R-S", "--switch-times", "3.0"],
            ["--modes", "-R-R", "--task", "{d}/broken.yaml"],
            ["--modes", "-R-R", "--task", "{d}/list.yaml"],
            ["--modes", "-R-R", "--task", "{d}/unknown.yaml"],
            ["--modes", "-R-R", "--task", "{d}/negative.yaml"],
            ["--modes", "-R-R", "--task", "{d}/missing.yaml"],
            ["--modes", "-R-R", "--out", UNWRITABLE],
            ["--modes", "-R-R", "--frobnicate"],
        ],
    ),
    "benchmark": (
        benchmark.main,
        [
            ["--config", "{d}/missing.yaml"],
            ["--config", "{d}/broken.yaml"],
            ["--config", "{d}/policies.yaml"],
            ["--out", UNWRITABLE, "--quick"],
            ["--frobnicate"],
        ],
    ),
    "evaluate": (
        evaluate.main,
        [
            [],
            ["--policy", "teleport"],
            ["--policy", "{d}/not_a_run"],
            ["--policy", "{d}/run_without_env_id"],
            ["--policy", "fixed", "--episodes", "0"],
            ["--policy", "fixed", "--seeds", "-1"],
            ["--policy", "fixed", "--seeds", "x"],
            ["--policy", "fixed", "--physics", "mujoco"],
            ["--policy", "fixed", "--env-id", "CartPole-v9"],
            ["--policy", "fixed", "--out", UNWRITABLE],
        ],
    ),
    "run_planner": (
        run_planner.main,
        [
            ["--it-max", "0"],
            ["--seed", "x"],
            ["--task", "random:-1"],
            ["--out", UNWRITABLE],
        ],
    ),
    "paper": (paper.main, [["--config", "{d}/missing.yaml"], ["--config", "{d}/broken.yaml"]]),
    "zoo": (zoo.main, [["--frobnicate"]]),
}


def _exit_status(main, argv) -> int:
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


@pytest.mark.parametrize(
    ("cli", "index"), [(c, i) for c, (_, cases) in CASES.items() for i in range(len(cases))]
)
def test_bad_arguments_give_one_line_and_status_2(cli, index, bad_files, capsys):
    main, cases = CASES[cli]
    argv = [a.format(d=bad_files) for a in cases[index]]
    assert _exit_status(main, argv) == 2, argv
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, (argv, err)
    assert "error" in lines[0] and "Traceback" not in err


@pytest.mark.parametrize(
    "argv",
    [
        ["wag_gym.plan", "--modes", "-R-R", "--out", UNWRITABLE],
        ["experiments.benchmark", "--config", "/nonexistent.yaml"],
        ["experiments.evaluate", "--policy", "teleport"],
        ["experiments.run_planner", "--task", "random:x"],
        ["agents.train", "--algo", "nope", "--env-id", "X", "--timesteps", "1"],
    ],
)
def test_the_exit_status_and_stderr_of_a_real_process(argv):
    proc = subprocess.run(
        [sys.executable, "-m", *argv], capture_output=True, text=True, cwd=ROOT, timeout=300
    )
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert "Traceback" not in proc.stderr and proc.stdout == ""


def test_help_documents_every_option(capsys):
    """``--help`` of each CLI lists every option with a help text."""
    for name, parser in (
        ("plan", plan.parser()),
        ("benchmark", benchmark.parser()),
        ("evaluate", evaluate.parser()),
        ("train", train.build_parser()),
    ):
        for action in parser._actions:
            if action.option_strings and action.dest != "help":
                assert action.help, f"{name}: {action.option_strings} has no help"
