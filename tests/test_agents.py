"""agents: smoke training of every algorithm, reload + deterministic evaluation, resume, CLI errors.

Everything runs with physics="model", DummyVecEnv and a few hundred steps, so the whole module
takes well under a minute and a half.
"""

from __future__ import annotations

import csv
import json
import math
import pickle
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from agents import config as agent_config
from agents import envs, train
from agents.callbacks import EVAL_COLUMNS
from experiments import benchmark, training_profile
from wag_gym.evaluation import sb3
from wag_gym.evaluation.config import UsageError
from wag_gym.evaluation.harness import evaluate

# Small rollouts / early learning so that a few hundred steps exercise the updates.
FAST = {
    "ppo": ["n_steps=64", "batch_size=64", "n_epochs=2"],
    "a2c": ["n_steps=8"],
    "sac": ["learning_starts=64", "batch_size=32", "buffer_size=2000"],
    "dqn": ["learning_starts=64", "batch_size=32", "buffer_size=2000", "target_update_interval=64"],
    "maskable_ppo": ["n_steps=64", "batch_size=64", "n_epochs=2"],
    "hybrid_ppo": ["n_steps=64", "batch_size=64", "n_epochs=2"],
}
ENV_OF = {
    "ppo": "WholeArmGraspBox-v0",
    "a2c": "WholeArmGraspBox-v0",
    "sac": "WholeArmGraspBox-v0",
    "dqn": "WholeArmGraspDiscrete-v0",
    "maskable_ppo": "WholeArmGraspDiscrete-v0",
    "hybrid_ppo": "WholeArmGraspParam-v0",
}


def _argv(algo: str, out: Path, steps: int = 256, env_id: str | None = None, sets=()) -> list:
    argv = [
        "--algo", algo,
        "--env-id", env_id or ENV_OF[algo],
        "--timesteps", str(steps),
        "--n-envs", "2",
        "--seed", "0",
        "--out", str(out),
    ]  # fmt: skip
    for item in [
        "vec_env=dummy",
        "progress_bar=false",
        "eval.freq=128",
        "checkpoint.freq=128",
        *FAST[algo],
        *sets,
    ]:
        argv += ["--set", item]
    return argv


def _rows(path: Path) -> list[dict]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("algo", list(sb3.ALGOS))
def test_smoke_train_save_reload_evaluate(algo, tmp_path):
    out = train.main(_argv(algo, tmp_path / algo))
    for name in ("model.zip", "config.yaml", "versions.json", "progress.csv", "best_model.zip"):
        assert (out / name).is_file(), name
    assert sorted(p.name for p in (out / "checkpoints").glob("*.zip")) == [
        "rl_model_128_steps.zip",
        "rl_model_256_steps.zip",
    ]
    rows = _rows(out / "evaluations.csv")
    assert tuple(rows[0]) == EVAL_COLUMNS
    assert [int(r["timesteps"]) for r in rows] == [128, 256]
    assert all(0.0 <= float(r["success_rate"]) <= 1.0 for r in rows)

    config = yaml.safe_load((out / "config.yaml").read_text())
    assert config["algo"] == algo and config["num_timesteps"] == 256
    versions = yaml.safe_load((out / "versions.json").read_text())
    assert set(versions) >= {"python", "numpy", "torch", "sb3", "sb3-contrib", "gymnasium"}
    assert {"pybullet", "wag_gym"} <= set(versions)

    policy = sb3.load_agent(out)
    assert policy.model.num_timesteps == 256
    first = evaluate(policy, config["env_id"], [None, None], physics="model")
    again = evaluate(policy, "WholeArmGrasp-v0", [None, None], physics="model")  # any id
    assert [r.cost for r in first] == [r.cost for r in again]
    assert [r.success for r in first] == [r.success for r in again]
    summary = envs.eval_summary(first, 0.01)
    assert summary["mean_reward"] <= -0.99  # every plan costs more than 99 raw (-0.01 each)
    assert math.isnan(summary["mean_cost"]) or summary["mean_cost"] > 99.0


def test_random_family_evaluates_held_out_tasks_deterministically(tmp_path):
    out = train.main(
        _argv(
            "maskable_ppo",
            tmp_path / "random",
            steps=128,
            env_id="WholeArmGraspRandomDiscrete-v0",
            sets=["env_kwargs.task_pool=4", "eval.n_episodes=3", "checkpoint.freq=0"],
        )
    )
    config = sb3.read_run_config(out)
    policy = sb3.load_agent(out)
    seeds = envs.eval_task_seeds(config["env_id"], agent_config.run_settings(config))
    assert seeds == [10_000, 10_001, 10_002]
    first = [r.cost for r in evaluate(policy, "WholeArmGrasp-v0", seeds, physics="model")]
    assert first == [r.cost for r in evaluate(policy, config["env_id"], seeds, physics="model")]


def test_eval_tasks_must_be_held_out_of_the_training_pool(tmp_path, capsys):
    argv = _argv(
        "maskable_ppo",
        tmp_path / "overlap",
        env_id="WholeArmGraspRandomDiscrete-v0",
        sets=["env_kwargs.task_pool=8", "eval.task_seed_start=3"],
    )
    with pytest.raises(SystemExit) as exc:
        train.parse_args(argv)
    assert exc.value.code == 2
    assert "evaluation tasks must be held out" in capsys.readouterr().err


def test_resume_continues_timesteps_and_vecnormalize(tmp_path):
    sets = ["normalize.enabled=true"]
    first = train.main(_argv("ppo", tmp_path / "first", sets=sets))
    checkpoint = first / "checkpoints" / "rl_model_128_steps.zip"
    assert sb3.sibling_path(checkpoint, "vecnormalize").is_file()
    assert (first / "vecnormalize.pkl").is_file()

    resumed = train.main(
        [*_argv("ppo", tmp_path / "resumed", steps=128, sets=sets), "--resume", str(checkpoint)]
    )
    config = yaml.safe_load((resumed / "config.yaml").read_text())
    assert config["num_timesteps"] == 256 and config["resumed_from"] == str(checkpoint)
    assert [int(r["timesteps"]) for r in _rows(resumed / "evaluations.csv")] == [256]
    policy = sb3.load_agent(resumed)
    assert policy.model.num_timesteps == 256
    # the statistics continued from the checkpoint's (~130 samples) instead of starting afresh
    with (resumed / "vecnormalize.pkl").open("rb") as fh:
        assert pickle.load(fh).obs_rms.count > 200
    assert policy.obs_normalizer.obs_rms.count > 200  # and the policy normalises with them


def test_off_policy_resume_loads_the_replay_buffer(tmp_path):
    sets = ["checkpoint.save_replay_buffer=true"]
    first = train.main(_argv("dqn", tmp_path / "first", sets=sets))
    checkpoint = first / "checkpoints" / "rl_model_256_steps.zip"
    assert sb3.sibling_path(checkpoint, "replay_buffer").is_file()
    resumed = train.main(
        [*_argv("dqn", tmp_path / "resumed", steps=128, sets=sets), "--resume", str(checkpoint)]
    )
    model = sb3.load_model(sb3.ALGOS["dqn"], resumed / "model.zip")
    assert model.num_timesteps == 384
    # 127 transitions per env at the checkpoint (saved before the last step's is stored) + 64
    assert model.replay_buffer.size() == 127 + 64


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--algo", "td3", "--env-id", "WholeArmGraspBox-v0"], "unknown algo 'td3'"),
        (
            ["--algo", "sac", "--env-id", "WholeArmGraspDiscrete-v0"],
            "algo sac cannot train on 'WholeArmGraspDiscrete-v0'; allowed env ids: "
            "WholeArmGraspBox-v0, WholeArmGraspRandomBox-v0",
        ),
        (
            ["--algo", "maskable_ppo", "--env-id", "WholeArmGraspBox-v0"],
            "allowed env ids: WholeArmGraspDiscrete-v0, WholeArmGraspRandomDiscrete-v0",
        ),
        (["--algo", "ppo", "--env-id", "WholeArmGraspBox-v0", "--set", "lr"], "malformed --set"),
        (["--algo", "ppo", "--env-id", "WholeArmGraspBox-v0", "--set", "=1"], "malformed --set"),
        (
            ["--algo", "ppo", "--env-id", "WholeArmGraspBox-v0", "--set", "net=[64,"],
            "not valid YAML",
        ),
        (
            ["--algo", "ppo", "--env-id", "WholeArmGraspBox-v0", "--set", "learnin_rate=1"],
            "unknown hyperparameter(s) ['learnin_rate'] for PPO",
        ),
        (
            ["--algo", "ppo", "--env-id", "WholeArmGraspBox-v0", "--set", "eval.freq=often"],
            "eval.freq must be of type int",
        ),
        (["--algo", "ppo", "--env-id", "WholeArmGraspBox-v0", "--n-envs", "0"], ">= 1"),
    ],
)
def test_bad_cli_args_exit_with_one_line(argv, expected, capsys):
    with pytest.raises(SystemExit) as exc:
        train.parse_args([*argv, "--timesteps", "100"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("python -m agents.train: error: "), err
    assert expected in err


def test_cli_exit_status_in_a_subprocess():
    out = subprocess.run(
        [sys.executable, "-m", "agents.train", *"--algo nope --env-id X --timesteps 1".split()],
        capture_output=True,
        text=True,
        check=False,
        cwd=Path(__file__).resolve().parents[1],
    )
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        "python -m agents.train: error: unknown algo 'nope'; choose one of "
        "ppo, a2c, sac, dqn, maskable_ppo, hybrid_ppo"
    ]


def test_config_layers_and_overrides():
    overrides = agent_config.parse_overrides(
        ["learning_rate=1e-3", "eval.freq=500", "policy_kwargs.net_arch=[32, 32]", "x.y=true"]
    )
    assert overrides[0] == ("learning_rate", 1e-3)
    config = agent_config.resolve_config("maskable_ppo", "wag_gym:WholeArmGraspRandomDiscrete-v0")
    assert config["env_kwargs"] == {"physics": "model", "task_pool": 64}  # default <- section
    config = agent_config.resolve_config(
        "maskable_ppo", "WholeArmGraspDiscrete-v0", None, overrides
    )
    assert config["learning_rate"] == 1e-3 and config["eval"]["freq"] == 500
    assert config["eval"]["n_episodes"] == 10  # siblings of an overridden key are kept
    assert config["policy_kwargs"]["net_arch"] == [32, 32] and config["x"] == {"y": True}


@pytest.mark.parametrize("algo", list(sb3.ALGOS))
def test_committed_configs_resolve_for_every_allowed_id(algo):
    spec = sb3.ALGOS[algo]
    for env_id in spec.env_ids:
        settings, hyper = agent_config.split_config(spec, agent_config.resolve_config(algo, env_id))
        # the mismatch ids train and evaluate where their plant draw lives: PyBullet
        physics = "pybullet" if "Mismatch" in env_id else "model"
        assert settings.env_kwargs["physics"] == physics == settings.eval.physics, env_id
        assert "learning_rate" in hyper


def test_config_file_sections_must_be_env_ids(tmp_path):
    path = tmp_path / "custom.yaml"
    path.write_text("default:\n  learning_rate: 1.0e-4\nWholeArmGraspDiscrete-v0:\n  n_steps: 32\n")
    config = agent_config.resolve_config("maskable_ppo", "WholeArmGraspDiscrete-v0", path)
    assert config == {"learning_rate": 1e-4, "n_steps": 32}
    path.write_text("default: {}\nWholeArmGraspDiscrete: {}\n")
    with pytest.raises(UsageError, match="not 'default' or env ids"):
        agent_config.resolve_config("maskable_ppo", "WholeArmGraspDiscrete-v0", path)


def test_evaluate_cli_runs_agents_and_baselines_through_one_harness(tmp_path, capsys):
    from experiments import evaluate as ev

    run = train.main(_argv("maskable_ppo", tmp_path / "run", steps=128))
    capsys.readouterr()
    assert ev.main(["--policy", str(run), "--physics", "model", "--out", str(tmp_path / "a")]) == 0
    agent = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert agent["env_id"] == "WholeArmGraspDiscrete-v0" and agent["n_episodes"] == 1
    argv = [
        "--policy",
        "fixed",
        "--seeds",
        "0",
        "1",
        "--physics",
        "model",
        "--out",
        str(tmp_path / "b"),
    ]
    assert ev.main(argv) == 0
    fixed = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert fixed["n_episodes"] == 2 and fixed["success_rate"] == 1.0
    rows = _rows(tmp_path / "b" / "records.csv")
    assert len(rows) == 2 and float(rows[0]["cost"]) > 0
    # the same harness gives the same record for the same policy and task
    assert ev.main(argv[:-2]) == 0
    assert (
        json.loads(capsys.readouterr().out.strip().splitlines()[-1])["cost_mean"]
        == fixed["cost_mean"]
    )
    assert ev.main(["--policy", "nope"]) == 2
    assert "not a training run" in capsys.readouterr().err


def test_benchmark_full_quick_trains_ranks_ships_and_evaluates(tmp_path):
    """The whole --full pipeline on a tiny budget: every run trained, curves written, the best
    algorithm of each variant (by the documented rule, recomputed here) shipped and benchmarked
    with its mode-sequence figure."""
    dirs = {k: tmp_path / k for k in ("runs", "curves", "pre", "bench")}
    argv = ["--full", "--quick", "--runs", str(dirs["runs"]), "--curves-out", str(dirs["curves"])]
    argv += ["--pretrained-dir", str(dirs["pre"]), "--out", str(dirs["bench"])]
    assert benchmark.main(argv) == 0

    cfg = training_profile.load_profile_config(quick=True)
    rows = _rows(dirs["curves"] / "curves.csv")
    assert tuple(rows[0]) == training_profile.CURVE_COLUMNS
    last = {}
    for r in rows:  # rows of a run are in step order: keep its final evaluation
        last[(r["algo"], r["env_id"])] = r
    assert {(e["algo"], e["env_id"]) for e in cfg["fixed"]} <= set(last)

    def score(key):
        r = last[key]
        cost = float(r["mean_cost"])
        return float(r["success_rate"]), -cost if math.isfinite(cost) else -math.inf

    for e in cfg["fixed"] + cfg["randomized"]:
        env_id = e["env_id"]
        algos = [a for a, i in last if i == env_id]
        best = max(algos, key=lambda a: score((a, env_id)))
        shipped = yaml.safe_load((dirs["pre"] / env_id / "config.yaml").read_text())
        assert (shipped["algo"], shipped["env_id"]) == (best, env_id)
        assert (dirs["pre"] / env_id / "model.zip").is_file()
        assert not (dirs["pre"] / env_id / "checkpoints").exists()
    for e in cfg["randomized"]:  # trained with the winner of the fixed variant it is `like`
        like = [a for a, i in last if i == e["like"]]
        assert [a for a, i in last if i == e["env_id"]] == [
            max(like, key=lambda a: score((a, e["like"])))
        ]
    summary = (dirs["curves"] / "summary.md").read_text()
    assert "measured duration" in summary and "(shipped)" in summary
    for name in ("learning_curves_fixed-task.png", "learning_curves_randomized.png"):
        assert (dirs["curves"] / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    table = _rows(dirs["bench"] / "table.csv")
    names = {r["policy"] for r in table}
    assert {"agent-discrete", "agent-box", "agent-random-discrete", "planner-10"} <= names
    for r in table:
        if r["policy"].startswith("agent-") and r["task_set"] == "default":
            assert float(r["success_rate"]) == 1.0, r
    assert (dirs["bench"] / "figures" / "transition_graph_agent-discrete.png").is_file()
    assert "agents/pretrained" not in (dirs["bench"] / "table.md").read_text()

    # --reuse keeps finished runs (no retraining: the models are untouched)
    model = dirs["runs"] / f"{cfg['fixed'][0]['algo']}-{cfg['fixed'][0]['env_id']}-s0" / "model.zip"
    mtime = model.stat().st_mtime_ns
    res = training_profile.run_full(
        training_profile.PROFILE_CONFIG,
        dirs["runs"],
        dirs["curves"],
        dirs["pre"],
        quick=True,
        reuse=True,
    )
    assert model.stat().st_mtime_ns == mtime and len(res["durations"]) == len(last)


def test_benchmark_quick_evaluates_the_shipped_agents(tmp_path):
    """The README's main job on a tiny budget, with the committed agents/pretrained/ models."""
    assert benchmark.main(["--quick", "--out", str(tmp_path)]) == 0
    rows = [r for r in _rows(tmp_path / "table.csv") if r["policy"].startswith("agent-")]
    assert len({r["policy"] for r in rows}) == 4
    assert all(float(r["success_rate"]) == 1.0 for r in rows), rows


@pytest.mark.parametrize(
    "text, match",
    [
        ("seeds: [0]\nfixed: []\n", "lists no runs"),
        ("nope: 1\nfixed: []\n", "unknown keys"),
        ("fixed: [{algo: ppo, env_id: WholeArmGraspDiscrete-v0, timesteps: 10}]\n", "ppo"),
        (
            "fixed: [{algo: ppo, env_id: WholeArmGraspBox-v0, timesteps: 10}]\n"
            "randomized: [{env_id: WholeArmGraspRandomBox-v0, like: X, timesteps: 10}]\n",
            "like='X'",
        ),
        ("fixed: [{algo: ppo, env_id: WholeArmGraspBox-v0, timesteps: 0}]\n", "timesteps"),
    ],
)
def test_profile_config_errors_name_the_bad_value(tmp_path, text, match):
    path = tmp_path / "profile.yaml"
    path.write_text(text)
    with pytest.raises(UsageError, match=match):
        training_profile.load_profile_config(path)


def test_an_agent_evaluates_on_any_id(capsys):
    """A Box agent on the Discrete id (and the reverse): the agent decodes its own encoding."""
    from agents import PRETRAINED_DIR
    from experiments import evaluate as ev

    for run, env_id in (
        ("WholeArmGraspBox-v0", "WholeArmGraspDiscrete-v0"),
        ("WholeArmGraspDiscrete-v0", "WholeArmGraspRandomBox-v0"),
    ):
        argv = ["--policy", str(PRETRAINED_DIR / run), "--env-id", env_id, "--physics", "model"]
        assert ev.main(argv) == 0
        out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
        assert out["env_id"] == env_id and out["success_rate"] == 1.0


def test_zoo_files_are_generated_from_the_configs(tmp_path):
    from agents import zoo

    assert zoo.main(["--check"]) == 0
    stale = tmp_path / "zoo"
    stale.mkdir()
    (stale / "ppo.yml").write_text("WholeArmGraspBox-v0: {}\n")
    assert zoo.main(["--check", "--out", str(stale)]) == 1


def test_rl_zoo_trains_with_the_shipped_hyperparameters(tmp_path):
    from agents.zoo import ZOO_DIR

    proc = subprocess.run(
        [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "WholeArmGraspBox-v0"]
        + ["--gym-packages", "wag_gym", "-conf", str(ZOO_DIR / "ppo.yml"), "-n", "256"]
        + ["--eval-freq", "-1", "--seed", "0"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "env_kwargs={'physics': 'model'}" in proc.stdout  # the fast model physics
    assert list((tmp_path / "logs" / "ppo").glob("WholeArmGraspBox-v0_*/WholeArmGraspBox-v0.zip"))


def test_ship_copies_a_run_and_refuses_an_unfinished_one(tmp_path):
    from agents.ship import main as ship_main
    from agents.ship import ship_run

    run = tmp_path / "run"
    run.mkdir()
    assert ship_main([str(run), "--pretrained-dir", str(tmp_path / "pre")]) == 2  # no model.zip
    with pytest.raises(ValueError, match="not a finished training run: no model.zip"):
        ship_run(run, tmp_path / "pre")
    (run / "model.zip").write_bytes(b"zip")
    (run / "config.yaml").write_text("env_id: wag_gym:WholeArmGraspDexterousDiscrete-v0\n")
    (run / "checkpoints").mkdir()
    target = ship_run(run, tmp_path / "pre")
    assert target == tmp_path / "pre" / "WholeArmGraspDexterousDiscrete-v0"
    assert sorted(p.name for p in target.iterdir()) == ["config.yaml", "model.zip"]
    (target / "stale.txt").write_text("old")  # a re-ship replaces the directory
    assert ship_main([str(run), "--pretrained-dir", str(tmp_path / "pre")]) == 0
    assert not (target / "stale.txt").exists()
