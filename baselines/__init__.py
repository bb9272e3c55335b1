"""Baselines for the whole-arm grasp task: the paper's randomized planner (section 4.2).

- :class:`~baselines.planner.RandomizedPlanner`: subgoal generation along the nominal trajectory
  with random switching times (eq. 29-30) and selection of the cheapest sequence (eq. 31);
- :class:`~baselines.graph.TransitionGraph`: the contact-mode transition graph it builds;
- :mod:`baselines.policies`: the comparison baselines (random, fixed, greedy, planner,
  exhaustive) as policies over the same environment;
- :mod:`baselines.harness`: the one evaluation harness (:func:`~baselines.harness.evaluate`,
  :func:`~baselines.harness.summarize`, :class:`~baselines.harness.SB3Policy`);
- :mod:`baselines.figures`, :mod:`baselines.paper`, :mod:`baselines.run_all`,
  :mod:`baselines.plan`: figures, the paper reproduction, the results script and the CLI
  (imported on demand: they load matplotlib).
"""

from baselines.graph import Edge, Subgoal, TransitionGraph
from baselines.harness import EpisodeRecord, SB3Policy, evaluate, summarize
from baselines.planner import DISTRIBUTIONS, PlannerResult, RandomizedPlanner
from baselines.policies import (
    ExhaustivePolicy,
    ExhaustiveResult,
    FixedPolicy,
    GreedyPolicy,
    PlannerPolicy,
    Policy,
    RandomPolicy,
    exhaustive_search,
    make_policy,
)

__all__ = [
    "RandomizedPlanner",
    "PlannerResult",
    "DISTRIBUTIONS",
    "TransitionGraph",
    "Subgoal",
    "Edge",
    "Policy",
    "RandomPolicy",
    "FixedPolicy",
    "GreedyPolicy",
    "PlannerPolicy",
    "ExhaustivePolicy",
    "ExhaustiveResult",
    "exhaustive_search",
    "make_policy",
    "EpisodeRecord",
    "SB3Policy",
    "evaluate",
    "summarize",
]
