"""The randomized planner (section 4.2) and its contact-mode transition graph."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import wag_gym as wg
from baselines import RandomizedPlanner, TransitionGraph
from baselines.planner import CONSISTENCY_RTOL


@pytest.fixture(scope="module")
def planned(task, grasp):
    """One planner run with two generations (the paper's it_max = 2)."""
    return RandomizedPlanner(task, it_max=2, seed=3, theta0=grasp.theta).plan()


def _signature(res):
    return (
        res.modes,
        res.end_modes,
        res.switch_times,
        res.cost,
        res.n_evaluations,
        res.n_nodes,
        res.n_draws,
    )


def test_same_seed_same_plan(task, grasp, planned):
    again = RandomizedPlanner(task, it_max=2, seed=3, theta0=grasp.theta).plan()
    assert _signature(again) == _signature(planned)
    a, b = again.graph.to_dict(), planned.graph.to_dict()
    assert json.dumps(a) == json.dumps(b)


def test_different_seeds_explore_differently(task, grasp, planned):
    others = [RandomizedPlanner(task, it_max=1, seed=s, theta0=grasp.theta).plan() for s in (0, 1)]
    times = {tuple(n.t for n in r.graph.nodes) for r in [*others, planned]}
    assert len(times) > 1


def test_finds_a_plan_on_the_default_task(planned):
    assert planned.found
    assert planned.n_goal_nodes >= 1
    assert planned.modes[0] in {str(m) for m in wg.modes.modes_for_contacts((1, 3))}
    assert len(planned.modes) == len(planned.switch_times) + 1
    assert len(planned.end_modes) == len(planned.modes)
    assert planned.n_evaluations > 0 and planned.wall_time > 0
    assert planned.n_nodes == planned.graph.n_nodes


def test_every_edge_resolves_to_the_same_segment(task, planned):
    g = planned.graph
    assert g.edges
    for e in g.edges:
        parent, child = g.nodes[e.source], g.nodes[e.target]
        seg = wg.solve_segment(task, e.mode, parent.t, child.t, parent.theta, parent.theta_dot)
        assert seg.feasible, (e, seg.failure)
        assert seg.cost == pytest.approx(e.cost, rel=1e-12)
        assert seg.modes[-1] == child.mode_end
        np.testing.assert_allclose(seg.theta[-1], child.theta, rtol=0, atol=1e-12)
        # contacts are never lost: the child has every contact of its parent
        assert set(parent.contacts) <= set(child.contacts)
        assert e.order == child.depth == parent.depth + 1


def test_path_cost_is_the_sum_of_edges_and_matches_evaluate_plan(task, grasp, planned):
    g = planned.graph
    assert g.check_costs() == []
    path = g.min_cost_path()
    edges = g.path_edges(path[-1].id)
    assert sum(e.cost for e in edges) == pytest.approx(planned.cost, rel=1e-12)
    assert planned.segment_costs == [e.cost for e in edges]
    assert planned.consistent
    plan = wg.evaluate_plan(task, planned.modes, planned.switch_times, theta0=grasp.theta)
    assert plan.feasible
    assert abs(plan.cost - planned.cost) <= CONSISTENCY_RTOL * planned.cost
    assert plan.cost == planned.evaluated_cost


def test_min_cost_selection_picks_the_cheapest_goal(planned):
    g = planned.graph
    goals = g.goal_nodes()
    best = min(goals, key=lambda n: n.cost)
    assert planned.cost == best.cost
    assert g.min_cost_path()[-1].id == best.id
    assert all(math.isclose(n.t, g.t_goal) for n in goals)


def test_switching_times_follow_the_sampling_rules(task, planned):
    g = planned.graph
    min_segment = 0.1
    for e in g.edges:
        t0, t1 = g.nodes[e.source].t, g.nodes[e.target].t
        assert t1 - t0 >= min_segment - 1e-9
        # final-segment rule: no subgoal is left closer than min_segment to the goal
        assert t1 == task.t_goal or task.t_goal - t1 >= min_segment - 1e-9
        assert abs(t1 / task.dt - round(t1 / task.dt)) < 1e-6  # on the dt grid


def test_max_branching_bounds_children(task, grasp):
    res = RandomizedPlanner(
        task, it_max=1, seed=0, theta0=grasp.theta, max_branching=1, max_frontier=1
    ).plan()
    assert all(len(n.children) <= 1 for n in res.graph.nodes)
    assert res.found and res.consistent


def test_log_uniform_distribution_runs(task, grasp):
    res = RandomizedPlanner(
        task, it_max=1, seed=1, theta0=grasp.theta, switch_time_distribution="log_uniform"
    ).plan()
    assert res.found and res.consistent


def test_summary_and_export_are_json(planned):
    summary = json.loads(json.dumps(planned.plan_summary()))
    assert summary["modes"] == planned.modes and summary["consistent"] is True
    d = json.loads(planned.graph.to_json())
    assert d["n_nodes"] == planned.n_nodes == len(d["nodes"])
    assert d["nodes"][0]["mode"] is None
    assert all(len(n["mode"]) == 4 for n in d["nodes"][1:])
    assert all(e["label"] == str(e["order"]) for e in d["edges"])
    assert d["min_cost_path"][-1] in d["goal_nodes"]
    grouped = {i for ids in d["graphs"].values() for i in ids}
    assert grouped == set(range(1, d["n_nodes"]))


def test_graph_min_cost_and_cost_check_on_a_hand_built_graph():
    g = TransitionGraph(t_goal=2.0)
    z = np.zeros(4)
    root = g.add_root(z, z, (1, 3))
    a = g.add_child(root.id, 1.0, "-R-R", "-R-R", z, z, 50.0)
    g.add_child(a.id, 2.0, "-R-R", "-R-R", z, z, 60.0)  # 110
    b = g.add_child(a.id, 2.0, "-S-R", "-S-R", z, z, 40.0)  # 90: the cheapest
    c = g.add_child(root.id, 0.5, "-S-R", "-S-R", z, z, 10.0)  # cheap but not at the goal
    assert g.min_cost_path() == [root, a, b]
    assert [n.id for n in g.goal_nodes()] == [2, 3]
    assert g.transition_graphs() == {"-R-R": [1, 2, 3], "-S-R": [4]}
    assert g.check_costs() == []
    c.cost = 11.0  # corrupt a cumulative cost
    assert any("node 4" in p for p in g.check_costs())
    with pytest.raises(ValueError, match="1.0"):
        g.add_child(a.id, 1.0, "-R-R", "-R-R", z, z, 1.0)  # not after the parent
    with pytest.raises(ValueError, match="-1.0"):
        g.add_child(a.id, 1.5, "-R-R", "-R-R", z, z, -1.0)
    assert TransitionGraph(2.0).min_cost_path() == []


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"it_max": 0}, "it_max.*0"),
        ({"it_max": -3}, "it_max.*-3"),
        ({"min_segment": -0.1}, "min_segment.*-0.1"),
        ({"min_segment": 2.0}, "min_segment=2.0"),
        ({"min_segment": 5.0}, "min_segment=5.0"),
        ({"switch_time_distribution": "gaussian"}, "gaussian"),
        ({"retries": -1}, "retries.*-1"),
        ({"max_branching": 0}, "max_branching.*0"),
        ({"max_segment": 0.05}, "max_segment.*0.05"),
    ],
)
def test_bad_arguments_raise(task, grasp, kwargs, match):
    with pytest.raises(ValueError, match=match):
        RandomizedPlanner(task, theta0=grasp.theta, **kwargs)
