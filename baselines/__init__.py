"""Baselines for the whole-arm grasp task, above all the paper's randomized planner (section 4).

- :class:`~baselines.planner.RandomizedPlanner`: subgoal generation along the nominal trajectory
  with random switching times (eq. 29-30) and selection of the cheapest sequence (eq. 31);
- :class:`~baselines.graph.TransitionGraph`: the contact-mode transition graph it builds;
- :mod:`baselines.policies`: the comparison baselines (random, fixed, greedy, planner,
  exhaustive, receding horizon) as :class:`~wag_gym.evaluation.policy.Policy` objects over the
  same environment, measured by the one harness (:mod:`wag_gym.evaluation.harness`).
"""

from baselines.graph import Edge, Subgoal, TransitionGraph
from baselines.planner import DISTRIBUTIONS, PlannerResult, RandomizedPlanner
from baselines.policies import (
    POLICY_KINDS,
    ExhaustivePolicy,
    ExhaustiveResult,
    FixedPolicy,
    GreedyPolicy,
    GuidedPolicy,
    PlannerPolicy,
    RandomPolicy,
    RecedingHorizonPolicy,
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
    "POLICY_KINDS",
    "RandomPolicy",
    "RecedingHorizonPolicy",
    "FixedPolicy",
    "GreedyPolicy",
    "GuidedPolicy",
    "PlannerPolicy",
    "ExhaustivePolicy",
    "ExhaustiveResult",
    "exhaustive_search",
    "make_policy",
]
