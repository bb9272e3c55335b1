"""Baselines for the whole-arm grasp task: the paper's randomized planner (section 4.2).

- :class:`~baselines.planner.RandomizedPlanner`: subgoal generation along the nominal trajectory
  with random switching times (eq. 29-30) and selection of the cheapest sequence (eq. 31);
- :class:`~baselines.graph.TransitionGraph`: the contact-mode transition graph it builds.
"""

from baselines.graph import Edge, Subgoal, TransitionGraph
from baselines.planner import DISTRIBUTIONS, PlannerResult, RandomizedPlanner

__all__ = [
    "RandomizedPlanner",
    "PlannerResult",
    "DISTRIBUTIONS",
    "TransitionGraph",
    "Subgoal",
    "Edge",
]
