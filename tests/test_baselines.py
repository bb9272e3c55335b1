"""The comparison baselines, the evaluation harness, the figures, the planner CLI, the benchmark
--quick and the paper reproduction."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import wag_gym  # noqa: F401  (registers the environments)
from baselines.policies import (
    ExhaustivePolicy,
    FixedPolicy,
    GreedyPolicy,
    PlannerPolicy,
    RandomPolicy,
    exhaustive_search,
    make_policy,
)
from experiments import paper
from experiments.benchmark import load_benchmark_config
from experiments.benchmark import run as run_benchmark
from experiments.figures import (
    episode_figures,
    mode_label,
    plot_forces,
    plot_snapshots,
    plot_transition_graph,
)
from experiments.run_planner import main as plan_main
from wag_gym.envs.task_family import dexterous_split
from wag_gym.evaluation.harness import (
    RECORD_FIELDS,
    EpisodeRecord,
    evaluate,
    summarize,
    write_records_csv,
    write_summary_json,
)
from wag_gym.evaluation.policy import native_action
from wag_gym.evaluation.sb3 import SB3Policy
from wag_gym.modes import ContactMode

ROOT = Path(__file__).resolve().parents[1]
TASKS = [None, 0]  # the default task and task 0 of the randomized family
GRID = 0.5  # a coarse grid keeps the exhaustive search and greedy fast

TINY = {
    "random": {"seed": 0},
    "fixed": {"n_segments": 1},
    "greedy": {"grid": GRID, "horizons": (1, 2)},
    "planner": {"it_max": 1, "seed": 0},
    "exhaustive": {"grid": GRID},
}


@pytest.fixture(scope="module")
def model_env():
    env = gym.make("WholeArmGrasp-v0", physics="model")
    yield env
    env.close()


@pytest.fixture(scope="module")
def runs(model_env):
    """Every baseline, tiny budget, on the default task and task 0 (model physics)."""
    return {k: evaluate(make_policy(k, **kw), model_env, TASKS) for k, kw in TINY.items()}


def _is_png(path: Path) -> bool:
    return (
        path.is_file()
        and path.stat().st_size > 1000
        and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    )


@pytest.mark.parametrize("kind", sorted(TINY))
def test_every_baseline_gives_the_documented_records(runs, kind):
    records = runs[kind]
    assert [r.task for r in records] == ["default", "seed:0"]
    assert [r.task_seed for r in records] == TASKS
    for r in records:
        assert isinstance(r, EpisodeRecord)
        assert set(r.as_dict()) == set(RECORD_FIELDS)
        assert r.policy == kind and r.physics == "model"
        assert isinstance(r.success, bool) and (r.failure == "") == r.success
        assert r.n_segments == len(r.modes) == len(r.end_modes) >= 1
        assert all(ContactMode.parse(m).text == m for m in r.modes + r.end_modes)
        assert len(r.switch_times) <= r.n_segments
        assert all(0.0 < t < 2.0 for t in r.switch_times)
        assert r.switch_times == sorted(r.switch_times)
        assert r.cost >= 0.0 and r.planned_cost >= 0.0
        assert r.episode_cost >= r.cost
        assert 0.0 <= r.decision_time <= r.episode_time
        if r.success:
            assert r.final_t == pytest.approx(2.0)
            assert r.cost == pytest.approx(r.planned_cost, rel=1e-12)  # model physics
            assert r.episode_cost == pytest.approx(r.cost, rel=1e-12)  # no penalty
    planners = {"greedy", "planner", "exhaustive"}
    assert all((r.n_evaluations is not None) == (kind in planners) for r in records)
    assert all(r.n_evaluations > 0 for r in records if kind in planners)


def test_planning_baselines_solve_the_default_task(runs):
    for kind in ("fixed", "greedy", "planner", "exhaustive"):
        assert runs[kind][0].success, (kind, runs[kind][0].failure)
    assert runs["fixed"][0].modes == ["-R-R"] and runs["fixed"][0].switch_times == []


def test_replayed_plans_cost_what_the_policy_planned(runs):
    for kind in ("planner", "exhaustive", "greedy"):
        for r in runs[kind]:
            if r.success:
                assert r.planned_cost == pytest.approx(r.policy_planned_cost, rel=1e-5), kind


def test_random_and_planner_policies_are_deterministic_under_a_seed(model_env):
    def signature(policy):
        return [
            (r.modes, r.switch_times, r.cost, r.success, r.n_evaluations)
            for r in evaluate(policy, model_env, TASKS)
        ]

    assert signature(RandomPolicy(seed=7)) == signature(RandomPolicy(seed=7))
    random_runs = {tuple(map(str, signature(RandomPolicy(seed=s)))) for s in range(4)}
    assert len(random_runs) > 1
    assert signature(PlannerPolicy(it_max=1, seed=2)) == signature(PlannerPolicy(it_max=1, seed=2))


def test_exhaustive_is_the_grid_optimum_of_the_plans_on_its_grid(model_env, runs):
    """Exhaustive <= fixed (1, 2, 4 equal segments) and greedy: their plans lie on the grid."""
    for seed, ex in zip(TASKS, runs["exhaustive"]):
        others = [runs["fixed"][TASKS.index(seed)], runs["greedy"][TASKS.index(seed)]]
        for n in (2, 4):
            others += evaluate(FixedPolicy(n_segments=n), model_env, [seed])
        for r in others:
            if r.success:
                assert ex.success
                assert ex.policy_planned_cost <= r.planned_cost * (1 + 1e-6), (r.policy, seed)


def test_exhaustive_search_enumerates_with_pruning(task, grasp):
    coarse = exhaustive_search(task, grasp.theta, grid=1.0)
    assert coarse.found and coarse.complete
    # on a 1 s grid the sequences are -R-R to 2 s, or two segments switching at 1 s
    single = wag_gym.evaluate_plan(task, ["-R-R"], [], theta0=grasp.theta).cost
    two = wag_gym.evaluate_plan(task, ["-R-R", "-R-R"], [1.0], theta0=grasp.theta).cost
    assert coarse.cost == pytest.approx(min(single, two), rel=1e-12)
    assert coarse.plan is not None and coarse.plan.feasible
    assert coarse.plan.cost == pytest.approx(coarse.cost, rel=1e-12)
    assert coarse.n_precheck_rejects >= 1  # -R-S fails eq. 32 at rest at t = 0
    capped = exhaustive_search(task, grasp.theta, grid=GRID, max_evaluations=2)
    assert not capped.complete and capped.n_evaluations == 2
    with pytest.raises(ValueError, match="0.3"):
        exhaustive_search(task, grasp.theta, grid=0.3)
    with pytest.raises(ValueError, match="min_segment"):
        exhaustive_search(task, grasp.theta, grid=0.05, min_segment=0.1)


def test_summary_numbers_match_the_records(runs, tmp_path):
    records = [r for rs in runs.values() for r in rs]
    s = summarize(records)
    ok = [r for r in records if r.success]
    assert s["n_episodes"] == len(records) and s["n_success"] == len(ok)
    assert s["success_rate"] == pytest.approx(len(ok) / len(records))
    assert s["cost_mean"] == pytest.approx(np.mean([r.cost for r in ok]))
    assert s["cost_std"] == pytest.approx(np.std([r.cost for r in ok], ddof=1))
    assert s["cost_min"] == min(r.cost for r in ok) and s["cost_max"] == max(r.cost for r in ok)
    assert s["wall_time_mean"] == pytest.approx(np.mean([r.decision_time for r in records]))
    evals = [r.n_evaluations for r in records if r.n_evaluations is not None]
    assert s["evaluations_mean"] == pytest.approx(np.mean(evals))
    assert summarize(runs["fixed"])["evaluations_mean"] is None
    with pytest.raises(ValueError):
        summarize([])
    path = write_records_csv(records, tmp_path / "records.csv")
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == len(records) and tuple(rows[0]) == RECORD_FIELDS
    assert [float(r["cost"]) for r in rows] == pytest.approx([r.cost for r in records])
    js = json.loads(
        write_summary_json({"all": s, "bad": math.inf}, tmp_path / "s.json").read_text()
    )
    assert js["all"]["n_episodes"] == len(records) and js["bad"] is None


def test_harness_accepts_ids_and_rejects_bad_input(model_env):
    [r] = evaluate(FixedPolicy(), "WholeArmGraspRandom-v0", [3], physics="model")
    assert r.task == "seed:3" and r.physics == "model"
    with pytest.raises(ValueError, match="-1"):
        evaluate(FixedPolicy(), model_env, [-1])
    with pytest.raises(ValueError, match="moon"):
        evaluate(FixedPolicy(), "WholeArmGrasp-v0", physics="moon")
    with pytest.raises(ValueError, match="Nope-v0"):
        evaluate(FixedPolicy(), "Nope-v0")


def test_policy_arguments_are_validated(model_env):
    with pytest.raises(ValueError, match="teleport"):
        make_policy("teleport")
    with pytest.raises(ValueError, match="bogus"):
        make_policy("planner", bogus=1)
    with pytest.raises(ValueError, match="it_max"):
        PlannerPolicy(it_max=0)
    with pytest.raises(ValueError, match="0.3"):
        evaluate(GreedyPolicy(grid=0.3), model_env)
    with pytest.raises(ValueError, match="n_segments=30"):
        evaluate(FixedPolicy(n_segments=30), model_env)
    with pytest.raises(ValueError, match="-0.5"):
        ExhaustivePolicy(grid=-0.5)


def test_native_action_never_overshoots_the_requested_time(model_env):
    base = model_env.unwrapped
    model_env.reset()
    for t_next in (0.1, 0.25, 0.3333333, 1.9, 2.0):
        index, u = native_action(base, "-R-R", t_next)
        assert index == 0 and u.dtype == np.float32 and u.shape == (1,)
        t_exec = base._next_time(float(u[0]))
        assert t_next - 1e-6 <= t_exec <= t_next or (t_next >= 1.9 and t_exec <= 2.0)
    assert native_action(base, "-S-R", 2.0)[0] == 2


def test_sb3_adapter_passes_or_decodes_the_models_actions():
    pytest.importorskip("sb3_contrib")
    from sb3_contrib import MaskablePPO

    train = gym.make("WholeArmGraspDiscrete-v0", physics="model")
    model = MaskablePPO("MlpPolicy", train, n_steps=16, batch_size=16, seed=0)
    a = evaluate(SB3Policy(model), train, [None])
    b = evaluate(SB3Policy(model), "WholeArmGrasp-v0", [None], physics="model")
    assert a[0].policy == "MaskablePPO"
    assert (a[0].modes, a[0].switch_times, a[0].cost) == (b[0].modes, b[0].switch_times, b[0].cost)
    train.close()


def test_episode_graph_is_the_episodes_mode_sequence(model_env, tmp_path):
    from experiments.figures import episode_graph

    graphs = []
    policy = FixedPolicy(n_segments=4)
    (rec,) = evaluate(
        policy,
        model_env,
        [2],
        on_episode=lambda env, rec: graphs.append(episode_graph(env)),
    )
    g = graphs[0].to_dict()
    path = g["min_cost_path"]
    nodes = {n["id"]: n for n in g["nodes"]}
    assert len(path) == rec.n_segments + 1 and g["goal_nodes"] == [path[-1]]
    assert [nodes[i]["mode"] for i in path[1:]] == list(rec.modes)
    assert [nodes[i]["t"] for i in path[1:-1]] == pytest.approx(list(rec.switch_times))
    assert nodes[path[-1]]["cost"] == pytest.approx(rec.planned_cost, rel=1e-12)
    files = episode_figures(model_env, None, tmp_path, "agent", suffix="_a")
    assert sorted(f.name for f in files if f.suffix == ".png") == [
        "forces_a.png",
        "snapshots_a.png",
        "transition_graph_a.png",
    ]
    model_env.reset()
    with pytest.raises(ValueError, match="no segment"):
        episode_graph(model_env)


def test_figures_are_written(task, grasp, tmp_path, model_env):
    policy = PlannerPolicy(it_max=1, seed=3)
    files = []
    evaluate(
        policy,
        model_env,
        [None],
        on_episode=lambda env, rec: files.extend(
            episode_figures(env, policy.result, tmp_path, "test", suffix="_t")
        ),
    )
    names = sorted(p.name for p in files)
    assert names == [
        "forces_t.png",
        "snapshots_t.png",
        "trajectory_t.csv",
        "transition_graph_t.png",
    ]
    assert all(_is_png(p) for p in files if p.suffix == ".png")
    assert (tmp_path / "trajectory_t.csv").stat().st_size > 0
    sliding = wag_gym.evaluate_plan(task, ["-S-R", "SS-R"], [0.5], theta0=grasp.theta)
    g = plot_transition_graph(policy.result.graph.to_dict(), tmp_path / "g.png")
    s = plot_snapshots(task, sliding, tmp_path / "s.png", n_between=0)
    f = plot_forces(task, sliding, tmp_path / "f.png")
    assert all(_is_png(p) for p in (g, s, f))
    assert mode_label("-S-R", tex=False) == "S1R2" and mode_label("SS-R") == "SS-R"
    assert mode_label(None) == "start"


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--it-max", "0"], "--it-max: expected an integer >= 1"),
        (["--seed", "x"], "--seed: expected an integer"),
        (["--task", "random:-1"], "random:-1"),
        (["--task", "elsewhere"], "elsewhere"),
        (["--frobnicate"], "--frobnicate"),
    ],
)
def test_plan_cli_bad_arguments_give_one_line_and_status_2(argv, match, capsys):
    assert plan_main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error:") and match in err


def test_plan_cli_runs_and_writes(tmp_path, capsys):
    assert (
        plan_main(["--it-max", "1", "--seed", "0", "--physics", "model", "--out", str(tmp_path)])
        == 0
    )
    out = capsys.readouterr().out
    assert "modes: -R-R" in out and "planned_cost:" in out and "executed_cost (model):" in out
    assert (tmp_path / "trajectory.csv").is_file() and _is_png(tmp_path / "snapshots.png")


def test_plan_cli_no_traceback_in_a_subprocess():
    proc = subprocess.run(
        [sys.executable, "-m", "experiments.run_planner", "--task", "random:x"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        timeout=120,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and proc.stderr.strip().count("\n") == 0


def test_benchmark_quick(tmp_path):
    res = run_benchmark(out=tmp_path / "benchmark", quick=True)
    out = tmp_path / "benchmark"
    for name in ("table.md", "table.csv", "records.csv", "summary.json"):
        assert (out / name).stat().st_size > 0
    for name in ("transition_graph_default", "snapshots_default", "forces_default"):
        assert _is_png(out / "figures" / f"{name}.png")
    table = (out / "table.md").read_text()
    assert "machine:" in table and "total run time" in table and "exhaustive" in table
    rows = list(csv.DictReader((out / "table.csv").open()))
    cfg = load_benchmark_config(quick=True)
    assert len(rows) == 2 * len(cfg["policies"])
    assert {r["policy"] for r in rows} == {e["name"] for e in cfg["policies"]}
    assert res["meta"]["physics"] == "pybullet"
    for name in ("agent-discrete", "agent-random-box"):  # every shipped agent is drawn
        assert _is_png(out / "figures" / f"transition_graph_{name}.png")


def test_dexterous_benchmark_quick(tmp_path):
    """The tier's benchmark: every baseline on the tier's env, the exhaustive search on its
    decisions solving a tier task the zero-decision plans fail."""
    from experiments import CONFIG_DIR

    config = CONFIG_DIR / "dexterous.yaml"
    assert load_benchmark_config(config)["task_seeds"] == list(dexterous_split("held_out"))
    res = run_benchmark(config=config, out=tmp_path / "dex", quick=True)
    rows = {
        (r["policy"], r["task_set"]): r
        for r in csv.DictReader((tmp_path / "dex" / "table.csv").open())
    }
    tier = next(k for p, k in rows if p == "fixed" and k != "default")
    assert float(rows[("exhaustive", tier)]["success_rate"]) > float(
        rows[("fixed", tier)]["success_rate"]
    )
    assert res["meta"]["physics"] == "pybullet"


def test_paper_quick(tmp_path):
    assert paper.main(["--quick", "--out", str(tmp_path / "paper")]) == 0
    assert (tmp_path / "paper" / "report.md").read_text().startswith("# Paper reproduction")


def test_config_errors(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("policies:\n  - {kind: teleport}\n")
    with pytest.raises(ValueError, match="teleport"):
        load_benchmark_config(bad)
    with pytest.raises(ValueError, match="does not exist"):
        load_benchmark_config(tmp_path / "missing.yaml")
    bad.write_text("policies: [{kind: fixed}]\nquick: {frobnicate: 1}\n")
    with pytest.raises(ValueError, match="unknown quick keys"):
        load_benchmark_config(bad)
    bad.write_text("policies: [{kind: fixed}\n")
    with pytest.raises(ValueError, match="not valid YAML"):
        load_benchmark_config(bad)


def test_paper_mode_types_and_sequence_scan(task, grasp):
    types = paper.mode_type_table()
    assert [t["type"] for t in types] == ["RR", "RS", "2SR", "3S", "4S"]  # eq. 35
    assert sum(t["n_modes"] for t in types) == 35
    init = {r["mode"]: r for r in paper.initial_modes(task, grasp.theta)}
    assert init["-R-R"]["with_forces_eq32"] and init["-S-R"]["with_forces_eq32"]
    assert not init["-S-S"]["conditions_22_28"]
    scan = paper.scan_paper_sequence(task, grasp.theta, step=0.5)
    assert scan["n_plans"] == 1 and scan["modes"] == ["-R-R", "-R-R", "-S-R", "-R-R"]
    assert scan["n_feasible"] + sum(f["count"] for f in scan["failures"]) == scan["n_plans"]


def test_versus_pairs_each_episode_with_the_others_on_its_task_and_env_seed(tmp_path):
    """``versus``: a policy's successes against another's on the same task and env seed, each of
    the other's seeds a pair; the default task and failures make no pair; bad names refused."""
    from types import SimpleNamespace

    from experiments.benchmark import versus_markdown, versus_rows

    def rec(task, cost, success=True, env_seed=None, decision_time=1.0):
        seed = None if task == "default" else int(task.split(":")[1])
        return SimpleNamespace(task=task, task_seed=seed, env_seed=env_seed, success=success,
                               cost=cost, decision_time=decision_time)  # fmt: skip

    records = {
        "planner": [rec("seed:1", 100.0, decision_time=8.0), rec("seed:1", 110.0),
                    rec("seed:2", 90.0), rec("seed:3", 50.0, success=False, decision_time=3.0),
                    rec("default", 1.0, decision_time=100.0)],
        "agent": [rec("seed:1", 102.0, decision_time=0.1), rec("seed:2", 99.0, decision_time=0.2),
                  rec("seed:3", 60.0, decision_time=0.3), rec("seed:4", 10.0, decision_time=0.2),
                  rec("default", 2.0, decision_time=50.0)],
        "other": [rec("seed:1", 1.0, env_seed=7, decision_time=0.0)],
    }  # fmt: skip
    cfg = {"versus": ["planner"], "policies": [{"name": n} for n in records]}
    rows = versus_rows(cfg, records)["planner"]
    assert set(rows) == {"agent", "other"}
    agent = rows["agent"]  # pairs (1, 100), (1, 110), (2, 90)
    assert agent["pairs"] == 3
    assert agent["cost"] == pytest.approx((102 + 102 + 99) / 3)
    assert agent["other_cost"] == pytest.approx(100.0)
    assert agent["ratio"] == pytest.approx(101.0 / 100.0)
    # decision times over every task-set episode, failures included, the default task not
    assert agent["decision"] == pytest.approx(0.2)
    assert agent["other_decision"] == pytest.approx((8 + 1 + 1 + 3) / 4)
    assert agent["speedup"] == pytest.approx(3.25 / 0.2)
    assert rows["other"] == {"pairs": 0, "cost": None, "other_cost": None, "ratio": None,
                             "decision": 0.0, "other_decision": 3.25, "speedup": None}  # fmt: skip
    table = versus_markdown({"planner": rows}, "4 tasks")
    assert "| agent | 3 | 101.00 | 100.00 | 1.010 | 0.200 | 3.250 | 16.2 |" in table
    assert "| other | 0 | - | - | - | 0.000 | 3.250 | - |" in table
    config = tmp_path / "c.yaml"
    config.write_text("env: WholeArmGrasp-v0\npolicies:\n  - {kind: fixed}\nversus: [planner]\n")
    with pytest.raises(ValueError, match="versus must be a list of policy names"):
        load_benchmark_config(config)
