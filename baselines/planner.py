"""The paper's randomized planner (section 4.2, figs. 5-8, eq. 29-31).

The planner builds subgoals forward in time along the nominal trajectory ``q~(t)`` (the straight
line from ``q_start`` to ``q_goal``, :func:`wag_gym.trajectory.nominal_pose`):

(a) From a subgoal at ``t_j`` a next switching time ``t_j+1`` is drawn at random along the time
    axis (fig. 6). The object follows the rest-to-rest segment from ``q~(t_j)`` to ``q~(t_j+1)``
    (eq. 29-30), which :func:`wag_gym.solve_segment` builds by default.
(b) The inverse problem is solved on ``[t_j, t_j+1]`` for every mode of the contacts present that
    satisfies the counting conditions (22)-(23) (fig. 7). Every mode whose segment satisfies
    (22)-(28) and the force conditions at every instant gives a subgoal at ``t_j+1``, with the hand
    state reached there. A contact event (a link touching the object) joins the mode, so the
    child's contacts can grow. When no mode succeeds, a new ``t_j+1`` is drawn; after ``retries``
    such redraws the branch dies.
(c) Steps (a)-(b) repeat from the new subgoals until they reach ``t_goal`` (fig. 8); this
    *generation* of subgoals is iterated ``it_max`` times, and the mode sequence of least cost
    ``f_cost = sum_j int_{t_j}^{t_j+1} tau^T tau dt`` (eq. 31) over all subgoals at ``t_goal`` is
    selected.

Choices the paper leaves open (defaults, all parameters):

* **Graphs and generations.** All generations grow one :class:`~baselines.graph.TransitionGraph`
  from the same root (the initial state); every subgoal is kept. The paper's "three contact mode
  transition graphs for it_max = 2" (fig. 10) are read as the sub-graphs below the root grouped by
  the first segment's mode (``R1R2``, ``R1S2``, ``S1R2``), see
  :meth:`~baselines.graph.TransitionGraph.transition_graphs`. A generation starts again at the
  root and draws new switching times; a segment already solved from the same subgoal with the same
  mode and end time is not solved again (its subgoal, or its failure, is reused).
* **Switching-time distribution.** ``"uniform"``: ``t_j+1 ~ U[t_j + min_segment, t_hi]`` with
  ``t_hi = min(t_goal, t_j + max_segment)``. ``"log_uniform"``: the segment length
  ``t_j+1 - t_j`` is log-uniform on ``[min_segment, t_hi - t_j]`` (more short segments, hence more
  switches). Either way the time is rounded to the ``task.dt`` grid of the inverse problem and the
  *final-segment rule* applies: if ``t_goal - t_j+1 < min_segment`` then ``t_j+1 = t_goal``. So
  every segment lasts at least ``min_segment`` and no subgoal is stranded just short of the goal
  (a last segment may exceed ``max_segment`` by less than ``min_segment``).
* **Retries.** After a draw for which no mode succeeds, up to ``retries`` new draws are made
  (``1 + retries`` draws per expansion at most); then the branch dies (its subgoal stays in the
  graph as a leaf short of the goal). Redrawing also stops once every time that the draw can
  return has failed (e.g. near the goal, where the final-segment rule leaves only ``t_goal``).
* **Branching bounds.** ``max_branching`` caps the children per expansion: the candidate modes
  are then tried in a random order and the expansion stops after ``max_branching`` feasible ones
  (None: every candidate mode is solved, in the fixed order of
  :func:`wag_gym.modes.modes_for_contacts`). ``max_frontier`` caps the subgoals expanded per step
  of a generation: when more are produced, a random subset of that size is expanded and the others
  stay leaves (None: no cap; the default 16 is a safety bound that never binds on the default
  task, where few sliding segments succeed). Randomness comes only from
  ``numpy.random.default_rng(seed)``.
* **Cheap pre-check.** With ``precheck=True`` a candidate mode is first tested with
  :func:`wag_gym.check_feasibility` (24)-(28) at the start state and skipped when it fails. Off by
  default: on the default task it never rejects a mode (the failures are force conditions, eq.
  4-6, which it does not test) and a failing segment already stops at its first instant, for
  about the price of the check: it made ``it_max = 10`` about 25 % slower (``python -m
  experiments.speed.planner --precheck``).

After selection the chosen plan is evaluated again from scratch with
:func:`wag_gym.evaluate_plan`; :attr:`PlannerResult.consistent` records that its cost equals the
graph's path cost (relative 1e-9).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from baselines.graph import Subgoal, TransitionGraph
from wag_gym.grasp import initial_grasp
from wag_gym.mechanics.feasibility import check_feasibility
from wag_gym.mechanics.instant import counting_condition
from wag_gym.mechanics.inverse import PlanResult, SolverSettings, solve_segment
from wag_gym.modes import ContactMode, modes_for_contacts
from wag_gym.plan import evaluate_plan
from wag_gym.task import TaskParams
from wag_gym.trajectory import nominal_pose

__all__ = ["RandomizedPlanner", "PlannerResult", "DISTRIBUTIONS", "CONSISTENCY_RTOL"]

#: Switching-time distributions of :class:`RandomizedPlanner`.
DISTRIBUTIONS = ("uniform", "log_uniform")

#: Relative tolerance of the check "graph path cost == evaluate_plan cost".
CONSISTENCY_RTOL = 1e-9


def found_plan_fields(result) -> dict:
    """The JSON fields every search result shares: whether a plan was found, its requested and
    final modes, switching times, cost (None when none was found) and segment costs.

    Args:
        result: A :class:`PlannerResult` or :class:`~baselines.policies.ExhaustiveResult`.
    """
    return {
        "found": result.found,
        "modes": list(result.modes),
        "end_modes": list(result.end_modes),
        "switch_times": list(result.switch_times),
        "cost": result.cost if result.found else None,
        "segment_costs": list(result.segment_costs),
    }


@dataclass
class PlannerResult:
    """Outcome of :meth:`RandomizedPlanner.plan`.

    Attributes:
        found: Whether some subgoal reached ``t_goal``.
        modes: Canonical modes requested per segment of the chosen sequence.
        end_modes: Mode at each segment's end (differs from ``modes`` after a contact event).
        switch_times: The switching times ``t_1 < ... < t_N`` (``t_goal`` excluded).
        cost: Planned cost of the chosen sequence, eq. 31 (``inf`` when none was found).
        segment_costs: Cost of each segment of the chosen sequence.
        n_evaluations: Calls of :func:`wag_gym.solve_segment` (inverse-problem evaluations) by the
            search; the re-evaluation of the chosen plan is not counted.
        n_cache_hits: Segments not re-solved because the same one was solved before.
        n_prechecks: Calls of :func:`wag_gym.check_feasibility` (``precheck=True`` only).
        n_precheck_rejects: Modes skipped by the pre-check.
        n_draws: Switching times drawn.
        n_dead_branches: Expansions that exhausted their retries (or every possible
            ``t_j+1``).
        n_frontier_truncations: Generation steps where ``max_frontier`` dropped subgoals.
        wall_time: Wall time of the search and selection [s].
        n_nodes: Subgoals in the graph (root included).
        n_goal_nodes: Subgoals at ``t_goal``.
        graph: The transition graph.
        plan: The chosen plan re-evaluated by :func:`wag_gym.evaluate_plan` (None if none found).
        evaluated_cost: ``plan.cost`` (``nan`` if none found).
        consistent: Whether the re-evaluated plan is feasible and its cost equals ``cost`` to
            relative :data:`CONSISTENCY_RTOL` (False when none found).
        verify_time: Wall time of the re-evaluation [s].
        failures: Count of failed segments per failure description.
        seed: The seed.
        it_max: The number of generations.
    """

    found: bool
    modes: list[str]
    end_modes: list[str]
    switch_times: list[float]
    cost: float
    segment_costs: list[float]
    n_evaluations: int
    n_cache_hits: int
    n_prechecks: int
    n_precheck_rejects: int
    n_draws: int
    n_dead_branches: int
    n_frontier_truncations: int
    wall_time: float
    n_nodes: int
    n_goal_nodes: int
    graph: TransitionGraph
    plan: PlanResult | None
    evaluated_cost: float
    consistent: bool
    verify_time: float
    failures: dict[str, int] = field(default_factory=dict)
    seed: int = 0
    it_max: int = 0

    def plan_summary(self) -> dict:
        """A JSON-serialisable summary (no arrays, no graph)."""
        return {
            **found_plan_fields(self),
            "evaluated_cost": self.evaluated_cost if self.found else None,
            "consistent": self.consistent,
            "n_evaluations": self.n_evaluations,
            "n_cache_hits": self.n_cache_hits,
            "n_prechecks": self.n_prechecks,
            "n_precheck_rejects": self.n_precheck_rejects,
            "n_draws": self.n_draws,
            "n_dead_branches": self.n_dead_branches,
            "n_frontier_truncations": self.n_frontier_truncations,
            "wall_time": self.wall_time,
            "verify_time": self.verify_time,
            "n_nodes": self.n_nodes,
            "n_goal_nodes": self.n_goal_nodes,
            "failures": dict(self.failures),
            "seed": self.seed,
            "it_max": self.it_max,
        }


def _positive_int_or_none(name: str, value, minimum: int) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum} or None, got {value!r}")
    return int(value)


class RandomizedPlanner:
    """The randomized planner of section 4.2 (see the module docstring for the choices made).

    Args:
        task: Task parameters.
        it_max: Number of generations of subgoals (the paper's ``it_max``), >= 1.
        seed: Seed of ``numpy.random.default_rng``; the plan is a function of it.
        min_segment: Shortest segment [s], >= 0 and < ``t_goal``; also the final-segment rule's
            threshold. Rounded up to the ``task.dt`` grid (at least one step).
        max_segment: Longest segment [s] (None: up to the goal), >= ``min_segment``.
        retries: New draws of ``t_j+1`` after a draw for which no mode succeeds, >= 0.
        max_branching: Children per expansion at most (None: every feasible mode), >= 1.
        switch_time_distribution: ``"uniform"`` or ``"log_uniform"`` (module docstring).
        settings: Solver settings of the inverse problem.
        theta0: Initial joint angles (default :func:`wag_gym.initial_grasp`).
        max_frontier: Subgoals expanded per step of a generation at most (None: all), >= 1.
        precheck: Skip modes failing (24)-(28) at the start state (:func:`check_feasibility`).

    Raises:
        ValueError: naming the bad argument and its value.
    """

    def __init__(
        self,
        task: TaskParams,
        it_max: int = 2,
        seed: int = 0,
        min_segment: float = 0.1,
        max_segment: float | None = None,
        retries: int = 20,
        max_branching: int | None = None,
        switch_time_distribution: str = "uniform",
        settings: SolverSettings | None = None,
        theta0: np.ndarray | None = None,
        max_frontier: int | None = 16,
        precheck: bool = False,
    ) -> None:
        if not isinstance(task, TaskParams):
            raise ValueError(f"task must be a TaskParams, got {type(task).__name__}")
        if isinstance(it_max, bool) or not isinstance(it_max, (int, np.integer)) or it_max < 1:
            raise ValueError(f"it_max must be an integer >= 1, got {it_max!r}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
        try:
            min_segment = float(min_segment)
        except (TypeError, ValueError):
            raise ValueError(f"min_segment must be a number, got {min_segment!r}") from None
        if not math.isfinite(min_segment) or min_segment < 0.0:
            raise ValueError(f"min_segment must be finite and >= 0, got {min_segment!r}")
        if min_segment >= task.t_goal:
            raise ValueError(
                f"min_segment must be < t_goal={task.t_goal}, got min_segment={min_segment!r}"
            )
        if max_segment is not None:
            try:
                max_segment = float(max_segment)
            except (TypeError, ValueError):
                raise ValueError(f"max_segment must be a number, got {max_segment!r}") from None
            if not math.isfinite(max_segment) or max_segment <= 0.0 or max_segment < min_segment:
                raise ValueError(
                    f"max_segment must be finite, > 0 and >= min_segment={min_segment}, "
                    f"got {max_segment!r}"
                )
        if isinstance(retries, bool) or not isinstance(retries, (int, np.integer)) or retries < 0:
            raise ValueError(f"retries must be an integer >= 0, got {retries!r}")
        if switch_time_distribution not in DISTRIBUTIONS:
            raise ValueError(
                f"unknown switch_time_distribution {switch_time_distribution!r}: expected one of "
                f"{list(DISTRIBUTIONS)}"
            )
        if not isinstance(precheck, bool):
            raise ValueError(f"precheck must be a bool, got {precheck!r}")
        self.task = task
        self.it_max = int(it_max)
        self.seed = int(seed)
        self.min_segment = min_segment
        self.max_segment = max_segment
        self.retries = int(retries)
        self.max_branching = _positive_int_or_none("max_branching", max_branching, 1)
        self.max_frontier = _positive_int_or_none("max_frontier", max_frontier, 1)
        self.switch_time_distribution = switch_time_distribution
        self.settings = settings or SolverSettings()
        self.precheck = precheck
        self.theta0 = (
            initial_grasp(task).theta.copy()
            if theta0 is None
            else np.array(theta0, dtype=float).reshape(-1)
        )
        if self.theta0.shape != (4,) or not np.all(np.isfinite(self.theta0)):
            raise ValueError(f"theta0 must be 4 finite joint angles, got {theta0!r}")
        # time grid of the inverse problem: switching times are k * dt
        self._dt = task.dt
        self._n_goal = int(round(task.t_goal / task.dt))
        self._k_min = max(1, math.ceil(min_segment / task.dt - 1e-9))
        self._k_max = (
            self._n_goal if max_segment is None else max(self._k_min, int(max_segment / task.dt))
        )

    # ------------------------------------------------------------------------------ helpers
    def _time(self, k: int) -> float:
        return self.task.t_goal if k >= self._n_goal else round(k * self._dt, 12)

    def _draw_end(self, rng: np.random.Generator, k_j: int) -> int:
        """Draw the next switching time's grid index after ``k_j`` (final-segment rule applied)."""
        lo = k_j + self._k_min
        hi = min(self._n_goal, k_j + self._k_max)
        if lo >= hi:
            k = hi
        elif self.switch_time_distribution == "uniform":
            k = int(round(rng.uniform(lo, hi)))
        else:  # log_uniform segment length
            length = math.exp(rng.uniform(math.log(self._k_min), math.log(hi - k_j)))
            k = k_j + int(round(length))
        k = min(max(k, lo), hi)
        if self._n_goal - k < self._k_min:
            k = self._n_goal
        return k

    def _n_outcomes(self, k_j: int) -> int:
        """How many distinct grid indices :meth:`_draw_end` can return from ``k_j``."""
        lo = k_j + self._k_min
        hi = min(self._n_goal, k_j + self._k_max)
        if lo >= hi:
            return 1
        last_inner = self._n_goal - self._k_min  # later draws snap to the goal
        return max(0, min(hi, last_inner) - lo + 1) + (1 if hi > last_inner else 0)

    def _candidates(self, contacts: tuple[int, ...]) -> list[ContactMode]:
        """Modes of the contacts present that satisfy the counting conditions (22)-(23)."""
        modes = self._modes.get(contacts)
        if modes is None:
            modes = [m for m in modes_for_contacts(contacts) if counting_condition(m.codes) == 0]
            self._modes[contacts] = modes
        return modes

    def _solve(self, node: Subgoal, mode: ContactMode, k_end: int):
        """Solve one segment from ``node`` (cached on subgoal, mode and end time)."""
        key = (node.id, mode.text, k_end)
        if key in self._cache:
            self._stats["cache_hits"] += 1
            return self._cache[key]
        if self.precheck:
            self._stats["prechecks"] += 1
            q = nominal_pose(self.task.q_start, self.task.q_goal, self.task.t_goal, node.t)
            report = check_feasibility(
                self.task, q, node.theta, mode, theta_dot=node.theta_dot, settings=self.settings
            )
            if not report.feasible:
                self._stats["precheck_rejects"] += 1
                self._failures[report.condition] = self._failures.get(report.condition, 0) + 1
                self._cache[key] = None
                return None
        self._stats["evaluations"] += 1
        seg = solve_segment(
            self.task,
            mode,
            node.t,
            self._time(k_end),
            node.theta,
            node.theta_dot,
            self.settings,
            segment_index=node.depth,
        )
        if not seg.feasible:
            name = seg.failure.condition if seg.failure is not None else "infeasible"
            self._failures[name] = self._failures.get(name, 0) + 1
            self._cache[key] = None
            return None
        child = self._graph.add_child(
            node.id,
            self._time(k_end),
            mode,
            seg.modes[-1],
            seg.theta[-1],
            seg.theta_dot[-1],
            seg.cost,
            events=[e.as_dict() for e in seg.events],
            iteration=self._iteration,
        )
        self._steps[child.id] = k_end
        self._cache[key] = child
        return child

    def _expand(self, node: Subgoal, rng: np.random.Generator) -> list[Subgoal]:
        """Subgoals at one random ``t_j+1`` from ``node`` (fig. 7), with redraws on failure."""
        candidates = self._candidates(node.contacts)
        k_j = self._steps[node.id]
        n_outcomes = self._n_outcomes(k_j)
        tried: set[int] = set()
        for _ in range(1 + self.retries):
            if len(tried) >= n_outcomes:
                break  # every possible t_j+1 failed already: redrawing cannot help
            k_end = self._draw_end(rng, k_j)
            self._stats["draws"] += 1
            tried.add(k_end)
            order = candidates
            if self.max_branching is not None and len(candidates) > 1:
                order = [candidates[i] for i in rng.permutation(len(candidates))]
            children = []
            for mode in order:
                child = self._solve(node, mode, k_end)
                if child is not None:
                    children.append(child)
                    if self.max_branching is not None and len(children) >= self.max_branching:
                        break
            if children:
                return children
        self._stats["dead"] += 1
        return []

    # -------------------------------------------------------------------------------- plan
    def plan(self) -> PlannerResult:
        """Run ``it_max`` generations of subgoals and select the cheapest sequence (eq. 31).

        Returns:
            The :class:`PlannerResult`, with the chosen plan re-evaluated by
            :func:`wag_gym.evaluate_plan` and the consistency of the two costs recorded.
        """
        start = time.perf_counter()
        rng = np.random.default_rng(self.seed)
        self._graph = TransitionGraph(self.task.t_goal)
        root = self._graph.add_root(self.theta0, np.zeros(4), self.task.initial_contacts)
        self._steps = {root.id: 0}
        self._cache: dict = {}
        self._modes: dict = {}
        self._failures: dict[str, int] = {}
        self._stats = dict.fromkeys(
            (
                "evaluations",
                "cache_hits",
                "prechecks",
                "precheck_rejects",
                "draws",
                "dead",
                "truncations",
            ),
            0,
        )
        for it in range(self.it_max):
            self._iteration = it
            frontier = [root]
            while frontier:
                produced: list[Subgoal] = []
                for node in frontier:
                    produced.extend(
                        c for c in self._expand(node, rng) if not self._graph.is_goal(c)
                    )
                if self.max_frontier is not None and len(produced) > self.max_frontier:
                    keep = np.sort(rng.choice(len(produced), self.max_frontier, replace=False))
                    produced = [produced[i] for i in keep]
                    self._stats["truncations"] += 1
                frontier = produced
        path = self._graph.min_cost_path()
        wall = time.perf_counter() - start
        return self._result(path, wall)

    def _result(self, path: list[Subgoal], wall: float) -> PlannerResult:
        g = self._graph
        s = self._stats
        found = bool(path)
        nodes = path[1:]
        modes = [str(n.mode) for n in nodes]
        times = [n.t for n in nodes[:-1]]
        cost = path[-1].cost if found else math.inf
        plan = None
        evaluated = math.nan
        consistent = False
        t0 = time.perf_counter()
        if found:
            plan = evaluate_plan(
                self.task, modes, times, theta0=self.theta0, settings=self.settings
            )
            evaluated = plan.cost
            consistent = bool(
                plan.feasible and abs(evaluated - cost) <= CONSISTENCY_RTOL * max(abs(cost), 1e-300)
            )
        verify = time.perf_counter() - t0
        return PlannerResult(
            found=found,
            modes=modes,
            end_modes=[str(n.mode_end) for n in nodes],
            switch_times=times,
            cost=cost,
            segment_costs=[n.segment_cost for n in nodes],
            n_evaluations=s["evaluations"],
            n_cache_hits=s["cache_hits"],
            n_prechecks=s["prechecks"],
            n_precheck_rejects=s["precheck_rejects"],
            n_draws=s["draws"],
            n_dead_branches=s["dead"],
            n_frontier_truncations=s["truncations"],
            wall_time=wall,
            n_nodes=g.n_nodes,
            n_goal_nodes=len(g.goal_nodes()),
            graph=g,
            plan=plan,
            evaluated_cost=evaluated,
            consistent=consistent,
            verify_time=verify,
            failures=dict(sorted(self._failures.items())),
            seed=self.seed,
            it_max=self.it_max,
        )
