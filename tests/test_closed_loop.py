"""The closed loop on PyBullet's measured state and the model-plant mismatch (issue 10)."""

from __future__ import annotations

import json
import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import wag_gym as wg
from baselines.policies import RecedingHorizonPolicy, make_policy
from baselines.search import decision_planner
from wag_gym.envs import ENV_IDS
from wag_gym.envs.mismatch import MismatchRanges, PlantDraw, draw_plant
from wag_gym.envs.task_family import dexterous_split
from wag_gym.evaluation.harness import evaluate
from wag_gym.mechanics.contact import CF_GAP, contact_records
from wag_gym.mechanics.inverse import SolverSettings, solve_segment
from wag_gym.modes import decode_mode, is_canonical, mode_index
from wag_gym.trajectory import nominal_pose, segment_state_bc, segment_state_measured

MISMATCH_IDS = [i for i in ENV_IDS if "Mismatch" in i]


def _act(mode: str, t_next: float, env):
    return mode_index(mode), np.array([env.fraction_for(t_next)], dtype=np.float32)


def _fixed4(env) -> list:
    """All-rolling segments to those of 0.5, 1.0, 1.5 and 2 s still ahead, stepped; their
    (obs, reward, info)."""
    out = []
    for t_next in [t for t in (0.5, 1.0, 1.5, 2.0) if t > env.t + 1e-6]:
        obs, r, term, _, info = env.step(_act("-R-R", t_next, env))
        out.append((obs.tobytes(), r, json.dumps(info, sort_keys=True, default=str)))
        if term:
            break
    return out


# ---------------------------------------------------------------- the segment polynomial


def test_measured_segment_matches_its_six_conditions_and_is_the_hermite_at_zero_acceleration():
    q_a, q_b = np.array([0.01, 0.29, 0.3]), np.array([0.0, 0.2, 0.1])
    v_a, v_b = np.array([0.02, -0.05, 0.4]), np.array([0.0, -0.075, 0.0])
    a_a = np.array([-0.3, 0.2, 1.5])
    t_a, t_b = 0.5, 1.25
    q0, qd0, qdd0 = segment_state_measured(q_a, q_b, v_a, v_b, a_a, t_a, t_b, t_a)
    q1, qd1, qdd1 = segment_state_measured(q_a, q_b, v_a, v_b, a_a, t_a, t_b, t_b)
    for got, want in ((q0, q_a), (qd0, v_a), (qdd0, a_a), (q1, q_b), (qd1, v_b), (qdd1, 0 * a_a)):
        np.testing.assert_allclose(got, want, atol=1e-12)
    h = 1e-6
    for t in (0.6, 0.9, 1.2):  # velocity and acceleration are the derivatives of the pose
        qm, qdm, _ = segment_state_measured(q_a, q_b, v_a, v_b, a_a, t_a, t_b, t - h)
        qp, qdp, _ = segment_state_measured(q_a, q_b, v_a, v_b, a_a, t_a, t_b, t + h)
        _, qd, qdd = segment_state_measured(q_a, q_b, v_a, v_b, a_a, t_a, t_b, t)
        np.testing.assert_allclose((qp - qm) / (2 * h), qd, atol=1e-7)
        np.testing.assert_allclose((qdp - qdm) / (2 * h), qdd, atol=1e-5)
    for t in np.linspace(t_a, t_b, 7):  # a_a = 0 is the switching-on-the-move Hermite, bitwise
        for got, want in zip(
            segment_state_measured(q_a, q_b, v_a, v_b, np.zeros(3), t_a, t_b, t),
            segment_state_bc(q_a, q_b, v_a, v_b, t_a, t_b, t),
        ):
            assert got.tobytes() == want.tobytes()


def test_a_start_zero_is_todays_segment_bit_for_bit(task, grasp):
    base = solve_segment(task, "-R-R", 0.0, 0.5, grasp.theta)
    again = solve_segment(task, "-R-R", 0.0, 0.5, grasp.theta, a_start=np.zeros(3))
    for name in ("t", "q", "theta", "theta_dot", "tau", "f_n", "gap"):
        assert getattr(base, name).tobytes() == getattr(again, name).tobytes()
    assert base.cost == again.cost


def test_a_gap_at_a_measured_start_closes_within_the_stabilisation_time(task, grasp):
    """A measured start 0.6 mm off the contact, moving and accelerating: Baumgarte closes the
    gap, below 1 % within 7 / lam (0.14 s) and to rounding by the segment's end."""
    theta = grasp.theta.copy()
    theta[3] -= 0.003  # finger 2's distal link opens by ~0.6 mm
    q = nominal_pose(task.q_start, task.q_goal, task.t_goal, 0.0)
    p = task.packed()
    g0 = contact_records(p, q, np.zeros(3), theta, np.zeros(4))[3, CF_GAP]
    assert 3e-4 < g0 < 1e-3
    v_m, a_m = np.array([0.001, -0.002, 0.01]), np.array([0.0, -0.05, 0.2])
    seg = solve_segment(
        task, "-R-R", 0.0, 0.5, theta, np.zeros(4), q_start=q, v_start=v_m, a_start=a_m
    )
    assert seg.feasible, seg.failure
    np.testing.assert_allclose(seg.q[0], q, atol=1e-15)
    np.testing.assert_allclose(seg.q_dot[0], v_m, atol=1e-15)
    np.testing.assert_allclose(seg.q_ddot[0], a_m, atol=1e-12)
    lam = SolverSettings().baumgarte
    gap = np.abs(seg.gap[:, 3])
    assert gap[0] == pytest.approx(g0, rel=1e-9)
    assert gap[seg.t >= 7.0 / lam].max() < 0.01 * g0
    assert gap[-1] < 1e-9 and np.abs(seg.gap[-1, 1]) < 1e-9
    assert gap.max() <= g0 + 1e-12  # within the bound the env widens the gap check by


# ---------------------------------------------------------------- the env


def test_model_physics_closed_loop_is_the_open_loop_bit_for_bit():
    runs = []
    for feedback in ("open", "closed", "fallback"):
        env = gym.make("WholeArmGraspDexterous-v0", physics="model", feedback=feedback).unwrapped
        env.reset(seed=0, options={"task_seed": 1})
        rng = np.random.default_rng(3)
        trace = []
        for _ in range(6):
            mask = env.action_masks()
            trace.append(mask.tobytes())
            action = (int(rng.choice(np.flatnonzero(mask))), np.array([rng.uniform(), 0.5]))
            obs, r, term, _, info = env.step(action)
            info = {k: v for k, v in info.items() if k != "feedback"}
            trace.append((obs.tobytes(), r, json.dumps(info, sort_keys=True, default=str)))
            if term:
                break
        runs.append(trace)
    assert runs[0] == runs[1] == runs[2]


def test_closed_loop_starts_from_the_measured_state_and_is_bit_identical_under_a_seed():
    runs, plans = [], []
    for _ in range(2):
        env = gym.make("WholeArmGraspMismatch-v0").unwrapped
        _, info = env.reset(seed=1)
        assert info["plant"] == env.plant.as_dict() and info["feedback"] == "closed"
        env.step(_act("-R-R", 0.5, env))
        # the next decision starts from the world's state, and the planning copy knows it
        seg = env.segments[-1].execution
        assert env.theta.tobytes() == seg.theta[-1].tobytes()
        assert env.theta_dot.tobytes() == seg.theta_dot[-1].tobytes()
        plan = decision_planner(env, it_max=1, seed=0)
        plans.append((plan.found, plan.cost, [(a[0], a[1].tobytes()) for a in plan.actions]))
        twin = env.planning_copy()
        twin.step(plan.actions[0])
        first = twin.segments[-1].plan
        np.testing.assert_array_equal(first.q[0], seg.q[-1])
        np.testing.assert_array_equal(first.q_dot[0], seg.q_dot[-1])
        np.testing.assert_allclose(first.q_ddot[0], (seg.q_dot[-1] - seg.q_dot[-2]) / 1e-3)
        np.testing.assert_array_equal(first.theta[0], seg.theta[-1])
        runs.append(_fixed4(env))
        env.close()
    assert plans[0] == plans[1] and plans[0][0]
    assert runs[0] == runs[1]


def test_no_mismatch_closed_loop_agrees_with_the_open_loop_on_the_default_task():
    """The issue's agreement: end pose within 5 mm / 1 deg of the plan, cost within 10 % of
    the planned. The closed loop costs at most 2 % more than today's open loop; it costs less
    (101.97 against 104.42): starting from the measured joints, the PD terms no longer pull the
    hand back to the model's state at every switch, so the executed cost is nearer the plan's."""
    costs, planned, infos = {}, {}, {}
    for feedback in ("open", "closed"):
        env = gym.make("WholeArmGrasp-v0", feedback=feedback).unwrapped
        env.reset(seed=0)
        steps = _fixed4(env)
        infos[feedback] = [json.loads(s[2]) for s in steps]
        costs[feedback] = sum(i["cost"] for i in infos[feedback])
        last = infos[feedback][-1]
        assert last["is_success"], last["failure"]
        assert last["pose_error_mm"] < 5.0 and last["pose_error_deg"] < 1.0
        planned[feedback] = sum(i["planned_cost"] for i in infos[feedback])
        assert abs(costs[feedback] - planned[feedback]) <= 0.10 * planned[feedback]
        env.close()
    assert 0.95 * costs["open"] <= costs["closed"] <= 1.02 * costs["open"]
    assert costs["closed"] / planned["closed"] < costs["open"] / planned["open"]
    gaps = [i["start_gap"] for i in infos["closed"]]
    slips = [i["start_slip"] for i in infos["closed"]]
    assert 1e-6 < max(gaps) < 5e-4 and max(slips) < 5e-3  # Bullet's soft contacts
    assert max(i["start_gap"] for i in infos["open"]) < 1e-6
    assert all(i["contacts_measured"] == [1, 3] for i in infos["closed"])


def test_closed_loop_masks_are_the_refusals_at_the_measured_state():
    env = gym.make("WholeArmGraspMismatch-v0").unwrapped
    env.reset(seed=2)
    env.step(_act("-R-R", 1.0, env))
    assert env._measured is not None
    mask = env.action_masks()
    canon = [i for i in range(16) if is_canonical(i, env.contacts)]
    ok = {i: env.mode_refusal(decode_mode(i, env.contacts))[1] == 0 for i in canon}
    assert any(ok.values())
    assert all(mask[i] == ok[i] for i in canon)
    assert not any(mask[i] for i in range(16) if i not in canon)
    env.close()


def test_fallback_plans_a_segment_refused_at_the_measured_state_from_the_planned_one():
    """Tier task 5, planner-2's plan, no mismatch: at finger 1's touch (t = 0.785 s) PyBullet's
    impact leaves an acceleration spike, and SS-S needs a tensile force from the measured state.
    The closed loop fails there; the fallback plans that segment from the planned state, is the
    closed loop bit for bit before it, and reaches the goal."""
    runs = {}
    for feedback in ("closed", "fallback"):
        env = gym.make("WholeArmGraspDexterous-v0", feedback=feedback).unwrapped
        obs, _ = env.reset(options={"task_seed": 5})
        policy = make_policy("planner", it_max=2, seed=0)
        policy.reset(env)
        steps = []
        while True:
            action = policy.act(obs, env)
            mode = decode_mode(int(action[0]), env.contacts)
            why, mask = env.mode_refusal(mode)[0], env.action_masks()
            obs, _, term, _, info = env.step(action)
            steps.append((obs.tobytes(), why, bool(mask[int(action[0])]), info["fallback"]))
            if term:
                break
        runs[feedback] = (steps, info)
        env.close()
    closed, fallback = runs["closed"][0], runs["fallback"][0]
    assert "tensile normal force" in runs["closed"][1]["failure"]
    k = len(closed) - 1  # the closed loop's refused decision
    assert "tensile normal force" in closed[k][1]
    assert [s[0] for s in fallback[:k]] == [s[0] for s in closed[:k]]
    assert not any(s[3] for s in fallback[:k])
    assert fallback[k][1] == "" and fallback[k][2] and fallback[k][3]  # admitted, fell back
    assert runs["fallback"][1]["is_success"], runs["fallback"][1]["failure"]


# ---------------------------------------------------------------- the mismatch draw


def test_mismatch_draws_are_a_pure_function_of_the_seed_within_the_ranges():
    ranges = MismatchRanges()
    env = gym.make("WholeArmGraspMismatch-v0", physics="model").unwrapped
    draws = {}
    for seed in range(40):
        env.reset(seed=seed)
        draws[seed] = env.plant
        assert env.task == wg.DEFAULT_TASK  # the model never sees the draw
        again = draw_plant(ranges, np.random.default_rng(seed))
        assert again == env.plant
        p = env.plant
        assert abs(p.object_mass_scale - 1) <= ranges.object_mass
        assert abs(p.object_inertia_scale - 1) <= ranges.object_inertia
        assert abs(p.mu_scale - 1) <= ranges.mu
        assert abs(p.link_radius_offset) <= ranges.link_radius
        assert all(ranges.joint_damping[0] <= d <= ranges.joint_damping[1] for d in p.joint_damping)
        assert (p.torque_noise_relative, p.torque_noise_absolute) == (0.02, 0.05)
    env.reset(seed=7)
    assert env.plant == draws[7]
    assert len({d.noise_seed for d in draws.values()}) == len(draws)
    # the draws spread over their ranges
    mu = np.array([d.mu_scale for d in draws.values()])
    assert mu.min() < 0.85 and mu.max() > 1.15
    # the task family is drawn first: the mismatch never changes which task a seed gives
    plain = gym.make("WholeArmGraspDexterous-v0", physics="model").unwrapped
    mis = gym.make("WholeArmGraspDexterousMismatch-v0", physics="model").unwrapped
    plain.reset(seed=5)
    mis.reset(seed=5)
    assert plain.task == mis.task


def test_only_the_pybullet_plant_sees_the_draw():
    ranges = MismatchRanges(torque_noise_relative=0.0, torque_noise_absolute=0.0)
    env = gym.make("WholeArmGrasp-v0", mismatch=ranges).unwrapped
    env.reset(seed=4)
    p, scene = env.plant, env._physics._scene
    assert env.task == wg.DEFAULT_TASK
    assert scene.task == p.plant_task(wg.DEFAULT_TASK)
    assert scene.task.mu == pytest.approx(0.2 * p.mu_scale)
    assert scene.task.link_radius == pytest.approx(0.010 + p.link_radius_offset)
    assert scene.joint_damping == p.joint_damping
    c = scene.client
    assert c.getDynamicsInfo(scene.hand_id, 0)[1] == pytest.approx(scene.task.mu)
    assert c.getDynamicsInfo(scene.object_id, 2)[0] == pytest.approx(scene.task.object_mass)
    env.close()


def test_mismatch_arguments_are_checked():
    with pytest.raises(ValueError, match="feedback must be 'open'"):
        gym.make("WholeArmGrasp-v0", feedback="closedloop")
    with pytest.raises(ValueError, match="mismatch must be False, True, a .*MismatchRanges or"):
        gym.make("WholeArmGrasp-v0", mismatch="yes")
    with pytest.raises(ValueError, match="PlantDraw.mu_scale must be a finite factor > 0"):
        PlantDraw(1.0, 1.0, 0.0, 0.0, (0.0,) * 4, 0.0, 0.0, 0)
    with pytest.raises(ValueError, match="PlantDraw.joint_damping must be 4 finite"):
        PlantDraw(1.0, 1.0, 1.0, 0.0, (0.0,) * 3, 0.0, 0.0, 0)
    with pytest.raises(ValueError, match="PlantDraw.noise_seed must be an integer"):
        PlantDraw(1.0, 1.0, 1.0, 0.0, (0.0,) * 4, 0.0, 0.0, -1)
    with pytest.raises(ValueError, match=r"MismatchRanges.mu must be .* \[0, 1\)"):
        MismatchRanges(mu=1.5)
    with pytest.raises(ValueError, match="joint_damping must be"):
        MismatchRanges(joint_damping=(0.05, 0.0))
    with pytest.raises(ValueError, match="torque_noise_absolute must be"):
        MismatchRanges(torque_noise_absolute=-1.0)
    assert isinstance(draw_plant(MismatchRanges(), np.random.default_rng(0)), PlantDraw)


def test_a_fixed_plant_is_the_plant_of_every_reset_and_only_pybullet_sees_it():
    plant = PlantDraw(1.1, 0.95, 0.8, -0.001, (0.01, 0.0, 0.02, 0.0), 0.0, 0.0, 3)
    env = gym.make("WholeArmGraspMismatch-v0", mismatch=plant).unwrapped
    for seed in (0, 1):
        env.reset(seed=seed)
        assert env.plant is plant and env.task == env._base_task
        scene = env._physics._scene
        assert scene.task == plant.plant_task(env.task)
        assert scene.task.mu == pytest.approx(0.8 * env.task.mu)
    env.close()


# ---------------------------------------------------------------- the ids


@pytest.mark.parametrize(
    "env_id", ["WholeArmGraspMismatch-v0", "WholeArmGraspDexterousMismatch-v0"]
)
def test_mismatch_ids_pass_the_checker_in_pybullet(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id)
        check_env(env.unwrapped, skip_render_check=True)
        env.close()


@pytest.mark.parametrize("env_id", MISMATCH_IDS)
def test_mismatch_ids_are_closed_loop_with_mismatch_and_deterministic(env_id):
    env = gym.make(env_id)
    base = env.unwrapped
    assert base.feedback == "closed" and base.mismatch == MismatchRanges()
    obs0, info0 = env.reset(seed=3)
    mask = base.action_masks()
    obs1, info1 = env.reset(seed=3)
    assert obs0.tobytes() == obs1.tobytes() and info0 == info1 and info0["plant"]
    assert np.array_equal(mask, base.action_masks())
    env.close()


def test_mismatch_env_pickles_and_reset_redraws_the_same_plant():
    env = gym.make("WholeArmGraspMismatch-v0").unwrapped
    _, info = env.reset(seed=6)
    env.step(_act("-R-R", 0.5, env))
    clone = pickle.loads(pickle.dumps(env))
    with pytest.raises(RuntimeError, match="reset"):
        clone.step(_act("-R-R", 1.0, clone))
    _, again = clone.reset(seed=6)
    assert again == info
    env.reset(seed=6)
    assert _fixed4(clone) == _fixed4(env)
    clone.close()
    env.close()


# ---------------------------------------------------------------- the baselines


def test_receding_horizon_replans_from_the_measured_state():
    env = gym.make("WholeArmGraspMismatch-v0")
    records = [evaluate(RecedingHorizonPolicy(it_max=1), env, env_seeds=[1])[0] for _ in range(2)]
    r = records[0]
    assert r.success, r.failure
    assert r.env_seed == 1 and r.n_segments >= 2 and r.max_start_gap > 1e-4
    assert r.goal_error_mm < 5.0 and r.goal_error_deg < 1.0
    assert records[0].cost == records[1].cost and records[0].modes == records[1].modes
    policy = make_policy("receding", it_max=1, seed=2)
    [other] = evaluate(policy, env, env_seeds=[1])
    assert len(policy.results) == other.n_segments and all(p.found for p in policy.results)
    env.close()
    with pytest.raises(ValueError, match="env_seeds must be a non-empty"):
        evaluate(policy, "WholeArmGrasp-v0", physics="model", env_seeds=[-1])
    assert math.isfinite(policy.planned_cost)


def test_env_seeds_per_task():
    env = gym.make("WholeArmGraspMismatch-v0", physics="model")
    records = evaluate(make_policy("fixed"), env, [None, 3], env_seeds=[1, 2], env_seed_stride=1000)
    assert [r.env_seed for r in records] == [1, 2, 4001, 4002]
    assert [r.task for r in records] == ["default", "default", "seed:3", "seed:3"]
    with pytest.raises(ValueError, match="env_seed_stride must be an integer >= 1"):
        evaluate(make_policy("fixed"), env, env_seeds=[1], env_seed_stride=0)
    env.close()


# ---------------------------------------------------------------- the experiment


def test_closed_loop_experiment_quick(tmp_path):
    from experiments import closed_loop

    assert closed_loop.main(["--quick", "--out", str(tmp_path)]) == 0
    table = (tmp_path / "table.md").read_text()
    for text in ("machine:", "commit", "config: `", "wall time:", "| receding-10 | closed |"):
        assert text in table
    assert (tmp_path / "trajectories.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    summary = json.loads((tmp_path / "summary.json").read_text())
    pairs = summary["sections"]["nominal"]["closed_vs_open"]
    assert {p["closed"] for p in pairs} >= {"fixed-4-closed", "receding-10", "fixed-4-fallback"}
    for name in ("mismatch", "nominal"):
        assert (tmp_path / f"records_{name}.csv").stat().st_size > 0
    row = summary["sections"]["mismatch"]["policies"]["receding-10"]["default"]
    assert row["n_episodes"] == 1 and row["start_gap_max"] > 1e-4
    # the segments column of the mismatch section (the first): the re-planner's solved
    # segments per episode, none for fixed-4
    header = next(line for line in table.splitlines() if line.startswith("| policy |"))
    column = [c.strip() for c in header.split("|")].index("segments")
    cells = {}
    for line in table.splitlines():
        if line.startswith(("| receding-10 | closed | default", "| fixed-4 | open | default")):
            cells.setdefault(line.split("|")[1].strip(), line.split("|")[column].strip())
    assert row["evaluations_mean"] >= 1
    assert cells == {"receding-10": f"{row['evaluations_mean']:.1f}", "fixed-4": "-"}


def test_closed_loop_configs(tmp_path):
    from experiments import CONFIG_DIR
    from experiments.closed_loop import load_closed_loop_config

    small = load_closed_loop_config(CONFIG_DIR / "closed_loop_small.yaml")
    full = load_closed_loop_config(CONFIG_DIR / "closed_loop.yaml")
    assert full["sections"]["mismatch"]["task_seeds"] == list(dexterous_split("held_out"))
    assert set(small["sections"]["mismatch"]["task_seeds"]) < set(
        full["sections"]["mismatch"]["task_seeds"]
    )
    assert small["sections"]["mismatch"]["policies"] == full["sections"]["mismatch"]["policies"]
    assert small["base_units"]["mismatch"] == 11 * 29 * 3 and full["base_units"] is None
    assert len(small["sections"]["mismatch"]["task_seeds"]) == 5
    bad = tmp_path / "bad.yaml"
    bad.write_text("sections: {a: {policies: [{kind: fixed}]}}\nfigure: {env: X}\n")
    with pytest.raises(ValueError, match="'figure' must be a mapping with env, open and closed"):
        load_closed_loop_config(bad)
    bad.write_text("sections: {a: {policies: [{kind: fixed}], frob: 1}}\n")
    with pytest.raises(ValueError, match=r"section 'a': unknown keys \['frob'\]"):
        load_closed_loop_config(bad)


def test_receding_max_segment_cuts_every_segment_and_replans():
    env = gym.make("WholeArmGraspDexterous-v0", physics="model").unwrapped
    obs, _ = env.reset(options={"task_seed": 4})
    policy = RecedingHorizonPolicy(it_max=1, seed=0, max_segment=0.25)
    policy.reset(env)
    spans = []
    while True:
        t0, continuing = env.t, env.continuing
        obs, _, term, _, info = env.step(policy.act(obs, env))
        if not continuing and not info["touch"]:
            spans.append(env.t - t0)
        if term:
            break
    assert info["is_success"], info["failure"]
    assert len(policy.results) == env.decisions >= 8  # one plan per decision
    assert max(spans[:-1]) <= 0.25 + 1e-6  # the final segment may stretch by < min_segment
    assert spans[-1] < 0.25 + env.min_segment
    with pytest.raises(ValueError, match="max_segment must be None or a time > 0"):
        RecedingHorizonPolicy(max_segment=0.0)


def test_segment_costs_add_up_to_the_harness_episode_cost(tmp_path):
    """experiments.segment_costs: the per-segment executed costs add up to the executed cost the
    harness records for the same episode, the planned ones to the plan's cost, and the first
    window is part of its segment."""
    from experiments import segment_costs

    assert segment_costs.main(["--quick", "--out", str(tmp_path)]) == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    settings = s["settings"]["execution_settings"]
    for feedback in ("open", "closed"):
        e = s["episodes"][f"fixed-4|{feedback}"]
        kwargs = {"feedback": feedback, "execution_settings": settings}
        record = evaluate(make_policy("fixed", n_segments=4), env_kwargs=kwargs)[0]
        assert e["success"] and record.success
        assert e["executed"] == pytest.approx(record.cost, rel=1e-12)
        assert e["planned"] == pytest.approx(record.planned_cost, rel=1e-12)
        assert len(e["segments"]) == 4
        assert all(0 < r["first"] < r["executed"] for r in e["segments"])
    # the first segment starts from the same state either way; the later ones differ
    open_, closed = (s["episodes"][f"fixed-4|{f}"]["segments"] for f in ("open", "closed"))
    assert open_[0] == closed[0] and open_[1] != closed[1]
    for r in open_:  # the PD's feedforward plus correction, a well-conditioned -R-R grasp
        assert 0.0 < r["max_torque"] < 50.0 and 0.01 < r["min_singular"] < 1.0


def test_segment_costs_run_a_named_draw_under_each_policys_executor(tmp_path):
    """segment_costs_singular.yaml: one draw of a held-out task (task_seed, env_seed), its two
    policies the same plan under executors that differ by the feedback's damping alone; the
    quick run records both and names the draw."""
    import dataclasses

    from experiments import CONFIG_DIR, segment_costs
    from wag_gym.evaluation.config import load_config
    from wag_gym.sim.executor import ExecutionSettings

    path = CONFIG_DIR / "segment_costs_singular.yaml"
    cfg = load_config(path, segment_costs.CONFIG_KEYS)
    undamped, damped = cfg["policies"]
    assert undamped["params"] == damped["params"] and "execution_settings" not in undamped
    base = ExecutionSettings.of(cfg["execution_settings"])
    assert ExecutionSettings.of(damped["execution_settings"]) == dataclasses.replace(
        base, feedback_damping=0.005
    )
    assert (cfg["task_seed"], cfg["env_seed"]) == (54, 55000) and 54 in dexterous_split("held_out")
    assert segment_costs.main(["--config", str(path), "--quick", "--out", str(tmp_path)]) == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert set(s["episodes"]) == {"encoding bound undamped|open", "encoding bound damped|open"}
    assert "task 54, reset seed 55000" in (tmp_path / "table.md").read_text()


def test_the_smallest_singular_value_of_an_executed_segment_is_the_kernels_on_its_plan():
    """experiments.segment_costs.smallest_singular_value on a segment whose "execution" is the
    plan's own states gives the smallest singular value of J_A the inverse problem's rank check
    recorded (eq. 24), over the same instants."""
    from types import SimpleNamespace

    from experiments.segment_costs import smallest_singular_value
    from wag_gym.envs.whole_arm_grasp import WholeArmGraspEnv

    env = WholeArmGraspEnv(physics="model")
    env.reset(seed=0)
    env.step((mode_index("-R-R"), np.array([0.25])))  # the first quarter of the task, rolling
    plan = env.segments[-1].plan
    own = SimpleNamespace(t=plan.t, q=plan.q, q_dot=plan.q_dot, theta=plan.theta,
                          theta_dot=plan.theta_dot)  # fmt: skip
    got = smallest_singular_value(env.task, plan, own)
    assert got == pytest.approx(plan.smallest_singular_values[:, 0].min(), rel=1e-6)
    assert 0.01 < got < 1.0


def test_the_versus_figure_draws_the_policies_with_both_ratios(tmp_path):
    """``targets``: a section's versus figure draws each policy with a cost ratio and a speedup,
    none without (no pair); nothing is drawn when no policy has both; bad targets refused."""
    from experiments import CONFIG_DIR
    from experiments.closed_loop import _versus_figure, load_closed_loop_config
    from wag_gym.evaluation.config import UsageError

    targets = {"cost_ratio": 1.05, "times_faster": 100.0, "success": 0.9}
    sec = {"title": "t", "task_set": "2 tasks"}
    summary = {p: {"2 tasks": {"success_rate": r}} for p, r in (("a", 1.0), ("b", 0.5))}
    row = {"pairs": 3, "cost": 1.0, "other_cost": 1.0, "ratio": 1.02, "decision": 0.01,
           "other_decision": 2.0, "speedup": 200.0}  # fmt: skip
    none = {**row, "pairs": 0, "cost": None, "other_cost": None, "ratio": None}
    path = _versus_figure("s", sec, summary, {"ref": {"a": row, "b": none}}, targets, tmp_path)
    assert path == tmp_path / "versus_s.png"
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert _versus_figure("t", sec, summary, {"ref": {"b": none}}, targets, tmp_path) is None
    assert _versus_figure("u", sec, summary, {}, targets, tmp_path) is None
    assert not (tmp_path / "versus_t.png").exists()
    base = CONFIG_DIR / "closed_loop.yaml"
    for bad, match in (
        ({"cost_ratio": 1.05, "times_faster": 100}, "exactly cost_ratio, times_faster, success"),
        ({**targets, "success": 1.5}, r"targets.success must be a number > 0 and <= 1"),
        ({**targets, "times_faster": -1}, "targets.times_faster must be a number > 0, got -1"),
        ({**targets, "cost_ratio": "x"}, "targets.cost_ratio must be a number > 0, got 'x'"),
    ):
        config = tmp_path / "c.yaml"
        config.write_text(f"base: {base}\ntargets: {json.dumps(bad)}\n")
        with pytest.raises(UsageError, match=match):
            load_closed_loop_config(config)
    config.write_text(f"base: {base}\ntargets: {json.dumps(targets)}\n")
    assert load_closed_loop_config(config)["targets"] == targets
