"""Baseline policies of WholeArmGrasp-v0, all behind one interface.

Every baseline is a :class:`~wag_gym.evaluation.policy.Policy` over the **same** environment
(the native ``WholeArmGrasp-v0`` action, see :mod:`wag_gym.evaluation.policy` for the planning
interface a policy sees). Planning policies use the analytic model (:func:`wag_gym.solve_segment`,
section 4.3) whatever the environment's physics; the harness (:mod:`wag_gym.evaluation.harness`)
measures what the environment then executes.

=============  ===============================================================================
name           what it does
=============  ===============================================================================
``random``     a uniformly random mode among those ``action_masks()`` allows and a uniform
               switching fraction ``u ~ U[0, 1]`` at every decision (seeded).
``fixed``      all-rolling (every contact rolls, ``-R-R`` at the start) when the mask allows it,
               else the first allowed mode; ``n_segments`` equal segments (default 1: one segment
               to ``t_goal``).
``greedy``     at every decision the candidate (mode, switching time) whose next segment has the
               least planned cost per second (below).
``planner``    the paper's randomized planner (:class:`~baselines.planner.RandomizedPlanner`,
               section 4.2) run once at reset, then its modes and switching times replayed.
``exhaustive`` every mode sequence with switching times on a time grid (branch and bound), the
               cheapest replayed: the best-known cost on that grid, the reference.
``receding``   receding horizon: at every decision the randomized planner on the env's
               decisions (:func:`baselines.search.decision_planner`) from the env's current
               state (in closed loop the measured one), and only its first decision executed.
=============  ===============================================================================

Beside them, :class:`GuidedPolicy` wraps a trained agent: its most probable actions first, a
small depth-first search of the model (the agent with lookahead), then replayed.

``planner`` and ``exhaustive`` are open loop: they plan once at reset and replay, whatever the
world does (with ``feedback="closed"`` the env still starts each segment from the measured
state, but the decisions are the plan's). ``receding`` closes the loop over the decisions.

On an environment with further decisions (:func:`extended_decisions`: ``event_rule="decide"``,
``redundancy`` or ``switch_on_move``) ``planner`` and ``exhaustive`` search the env's own
decisions (:mod:`baselines.search`) and replay the native actions found. At a stopping touch
the other baselines answer with the join rule's mode (:func:`answer_touch`): no decision, as
under today's rule.

Conventions shared by the planning policies:

* **Feasibility of a segment** is what the environment's :meth:`step` demands: the mode passes
  :func:`wag_gym.check_feasibility` (22)-(28), plus the contact-force problem of eq. 32 at rest
  when ``env.mask_forces``, at the segment's start; the inverse problem of the segment succeeds
  (:func:`wag_gym.solve_segment`); and no planned torque exceeds ``env.torque_limit``.
* **Cost** is the planned torque cost of eq. 31, ``int tau^T tau dt`` (the ``plan.cost`` of
  :func:`wag_gym.solve_segment`).
* **Switching times to actions**: :func:`~wag_gym.evaluation.policy.native_action` turns a
  desired next switching time into the fraction ``env.fraction_for(t_next)`` rounded *down* to
  float32.
* ``n_evaluations`` counts the policy's own calls of :func:`wag_gym.solve_segment` (inverse-problem
  evaluations) in the current episode; the environment's solve of the executed segment is not
  counted. ``planned_cost`` is the model cost the policy expects for the whole episode (None when
  it does not plan ahead).
"""

from __future__ import annotations

import contextlib
import hashlib
import inspect
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from baselines.planner import PlannerResult, RandomizedPlanner, found_plan_fields
from wag_gym.evaluation.policy import NativeAction, Policy, native_action, null_level
from wag_gym.mechanics.feasibility import check_feasibility
from wag_gym.mechanics.instant import counting_condition
from wag_gym.mechanics.inverse import PlanResult, SolverSettings, solve_segment
from wag_gym.modes import ContactMode, decode_mode, mode_index, modes_for_contacts
from wag_gym.task import TaskParams
from wag_gym.trajectory import nominal_pose

__all__ = [
    "RandomPolicy",
    "FixedPolicy",
    "GreedyPolicy",
    "PlannerPolicy",
    "ExhaustivePolicy",
    "ExhaustiveResult",
    "GuidedPolicy",
    "RecedingHorizonPolicy",
    "exhaustive_search",
    "all_rolling",
    "answer_touch",
    "extended_decisions",
    "segment_ok",
    "episode_entropy",
    "make_policy",
    "POLICY_KINDS",
    "TIME_GRID",
]

#: Default time grid [s] of the greedy candidates and of the exhaustive search (8 slots on 2 s).
TIME_GRID = 0.25


def _check_int(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _check_grid(name: str, value, t_goal: float | None = None) -> float:
    try:
        step = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number of seconds, got {value!r}") from None
    if not math.isfinite(step) or step <= 0.0:
        raise ValueError(f"{name} must be a finite time > 0 [s], got {value!r}")
    if t_goal is not None:
        n = t_goal / step
        if abs(n - round(n)) > 1e-9:
            raise ValueError(f"{name}={step} must divide t_goal={t_goal} into whole slots")
    return step


def all_rolling(contacts) -> ContactMode:
    """The mode in which every contact of ``contacts`` rolls (``-R-R`` for links 1 and 3)."""
    return ContactMode("".join("R" if k in tuple(contacts) else "-" for k in range(4)))


def segment_ok(seg: PlanResult, torque_limit: float) -> bool:
    """Whether a solved segment is feasible and within the torque limit (as the env demands)."""
    return bool(seg.feasible) and (
        len(seg.tau) == 0 or float(np.abs(seg.tau).max()) <= torque_limit
    )


class RandomPolicy(Policy):
    """A uniformly random allowed mode and a uniform switching fraction.

    Args:
        seed: The policy's seed. Each episode draws from its own generator, seeded at
            :meth:`reset` by ``seed`` and the episode's task and initial grasp
            (:func:`episode_entropy`): an episode's actions depend on the seed and the task,
            not on which episodes ran before it, so a sweep may run its episodes in any order
            or in parallel.
    """

    name = "random"

    def __init__(self, seed: int = 0) -> None:
        super().__init__()
        self.seed = _check_int("seed", seed, 0)
        self.rng = np.random.default_rng(self.seed)

    def reset(self, env) -> None:
        self.rng = np.random.default_rng([self.seed, episode_entropy(env)])

    def act(self, obs: np.ndarray, env) -> NativeAction:
        allowed = np.flatnonzero(env.action_masks())
        index = int(self.rng.choice(allowed))
        return index, np.array([self.rng.uniform()], dtype=np.float32)


def episode_entropy(env) -> int:
    """A 64-bit integer that names the env's current task and initial grasp: the SHA-256 of
    their ``repr`` (exact for floats), the same in every process."""
    text = repr(env.task) + repr(np.asarray(env.grasp.theta, dtype=float).tolist())
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "little")


class FixedPolicy(Policy):
    """All contacts rolling (else the first allowed mode) on ``n_segments`` equal segments.

    Args:
        n_segments: Number of equal segments ``[k T / n, (k + 1) T / n]`` (1: one segment to
            ``t_goal``); at most ``env.max_decisions`` and each at least ``env.min_segment``
            long (checked at reset).
    """

    name = "fixed"

    def __init__(self, n_segments: int = 1) -> None:
        super().__init__()
        self.n_segments = _check_int("n_segments", n_segments, 1)

    def reset(self, env) -> None:
        T = env.task.t_goal
        if self.n_segments > env.max_decisions or T / self.n_segments < env.min_segment - 1e-9:
            raise ValueError(
                f"n_segments={self.n_segments} does not fit the environment: at most "
                f"max_decisions={env.max_decisions} segments of at least "
                f"min_segment={env.min_segment} s in t_goal={T} s"
            )
        self._k = 0

    def act(self, obs: np.ndarray, env) -> NativeAction:
        if env.continuing:
            return answer_touch(env)
        mode = _rolling_or_first(env)
        self._k += 1
        t_next = env.task.t_goal * self._k / self.n_segments
        return native_action(env, mode, max(t_next, env.t + env.min_segment))


def _decode(index: int, env) -> ContactMode:
    return decode_mode(index, env.contacts)


def answer_touch(env) -> NativeAction:
    """The zero-decision answer to a stopping touch (``env.continuing``): the join rule's mode
    (``env.join_mode``), whatever the masks say, so that the episode goes as under today's
    rule (and fails where the join rule fails: choosing another mode would be a decision).
    The continuation ends at the stopped segment's switching time whatever the fraction."""
    return native_action(env, env.join_mode, env.task.t_goal)


def _grid_index(t: float, step: float) -> int:
    """Index of the grid point nearest ``t`` (executed times sit within ~1e-7 s of it)."""
    return int(round(t / step))


class GreedyPolicy(Policy):
    """Least planned cost per second of the next segment, over a small candidate set.

    Candidates at a decision at time ``t`` (grid index ``k = round(t / grid)``): every mode
    ``action_masks()`` allows, times every end time among the grid points ``(k + h) grid`` for
    ``h`` in ``horizons`` (default 1, 2 and 4 slots: 0.25, 0.5 and 1 s ahead) and ``t_goal``,
    keeping the times at least ``min_segment`` after ``t`` and not past ``t_goal``. Each candidate
    segment is solved with :func:`wag_gym.solve_segment` from the environment's current model
    state ``(t, theta, theta_dot)``; infeasible ones (see the module docstring) are skipped. The
    choice minimises ``cost / (t_next - t)`` (the mean torque power ``tau^T tau`` of the segment,
    the integrand of eq. 31): the raw cost would always prefer the shortest segment, although the
    episode must cover ``[0, t_goal]`` anyway. Ties go to the earlier candidate (mode order of the
    mask, then increasing time). If no candidate is feasible, the first allowed mode is requested
    to ``t_goal`` (the episode then fails in the environment). The end times lie on the grid, so
    on the same grid the exhaustive search can only do better.

    Args:
        grid: Time grid [s] of the end times (must divide ``t_goal``).
        horizons: Slots ahead considered, positive integers.
    """

    name = "greedy"

    def __init__(self, grid: float = TIME_GRID, horizons: tuple[int, ...] = (1, 2, 4)) -> None:
        super().__init__()
        self.grid = _check_grid("grid", grid)
        hs = tuple(horizons)
        if not hs:
            raise ValueError("horizons must name at least one number of slots ahead")
        self.horizons = tuple(_check_int("horizons entry", h, 1) for h in hs)

    def reset(self, env) -> None:
        _check_grid("grid", self.grid, env.task.t_goal)
        self.n_evaluations = 0
        self.planned_cost = 0.0

    def candidates(self, env) -> list[float]:
        """The candidate end times at the environment's current time."""
        T = env.task.t_goal
        k = _grid_index(env.t, self.grid)
        times = {min(round((k + h) * self.grid, 12), T) for h in self.horizons} | {T}
        return sorted(t for t in times if t >= env.t + env.min_segment - 1e-6)

    def act(self, obs: np.ndarray, env) -> NativeAction:
        if env.continuing:
            return answer_touch(env)
        best = None
        allowed = np.flatnonzero(env.action_masks())
        for index in allowed:
            mode = _decode(int(index), env)
            for t_next in self.candidates(env):
                self.n_evaluations += 1
                seg = solve_segment(
                    env.task, mode, env.t, t_next, env.theta, env.theta_dot, env.solver_settings
                )
                if not segment_ok(seg, env.torque_limit):
                    continue
                rate = seg.cost / (t_next - env.t)
                if best is None or rate < best[0]:
                    best = (rate, mode, t_next, seg.cost)
        if best is None:
            self.planned_cost = math.inf
            return native_action(env, _decode(int(allowed[0]), env), env.task.t_goal)
        self.planned_cost += best[3]
        return native_action(env, best[1], best[2])


def extended_decisions(env) -> bool:
    """Whether ``env`` offers decisions beyond today's (``event_rule="decide"``, ``redundancy``
    or ``switch_on_move``): the planning baselines then search the env's own decisions
    (:mod:`baselines.search`)."""
    return env.event_rule != "join" or env.redundancy or env.switch_on_move


class _ReplayPolicy(Policy):
    """Replays a plan computed at reset: modes and segment end times, or native actions."""

    def _set_plan(self, modes: list[str], ends: list[float], env) -> None:
        self._modes = list(modes)
        self._ends = list(ends)
        self._actions = None
        self._j = 0

    def _set_actions(self, actions: list[NativeAction]) -> None:
        self._actions = list(actions)
        self._j = 0

    def act(self, obs: np.ndarray, env) -> NativeAction:
        if self._actions is not None and self._j < len(self._actions):
            self._j += 1
            return self._actions[self._j - 1]
        if env.continuing:  # a touch inside a planned segment: continue it as planned
            return answer_touch(env)
        if self._actions is not None or self._j >= len(self._modes):
            # no plan (or it ran out): all-rolling to the goal
            return native_action(env, _rolling_or_first(env), env.task.t_goal)
        mode, t_next = self._modes[self._j], self._ends[self._j]
        self._j += 1
        return native_action(env, mode, max(t_next, env.t + env.min_segment))


def _rolling_or_first(env) -> ContactMode:
    """All-rolling if ``action_masks()`` allows it, else the first allowed mode."""
    mask = env.action_masks()
    mode = all_rolling(env.contacts)
    return mode if mask[mode_index(mode)] else _decode(int(np.flatnonzero(mask)[0]), env)


class PlannerPolicy(_ReplayPolicy):
    """The paper's randomized planner (section 4.2) run once at reset, then replayed.

    The planner runs on ``env.task`` from ``theta0 = env.grasp.theta`` with the environment's
    ``min_segment`` and solver settings; its chosen modes (canonical, requested per segment) and
    switching times are then replayed through :func:`native_action`. If it found no plan, the
    policy falls back to all-rolling to ``t_goal`` (the episode is then expected to fail). A plan
    of more than ``env.max_decisions`` segments cannot be replayed as planned (the environment
    makes the last decision run to ``t_goal``); with the defaults (``min_segment`` 0.1 s,
    ``max_decisions`` 10) the planner's chosen plans had at most 7 segments in the benchmark.

    On an environment with further decisions (:func:`extended_decisions`) the planner is
    :func:`baselines.search.decision_planner`: the same randomized subgoals on the env's own
    decisions, branching at touches over the new contact set's modes and over ``null_levels``
    for the redundant modes; its native actions are replayed.

    Args:
        it_max: Generations of subgoals (the paper's ``it_max``).
        seed: The planner's seed.
        null_levels: Levels of the null-space parameter tried on an env with ``redundancy``.
        **planner_kwargs: Further :class:`~baselines.planner.RandomizedPlanner` arguments
            (``retries``, ``max_branching``, ``switch_time_distribution``, ...); on an env with
            further decisions only ``retries`` and ``max_frontier``.

    Attributes:
        result: The last :class:`~baselines.planner.PlannerResult` or
            :class:`~baselines.search.DecisionPlan` (None before a reset).
    """

    name = "planner"

    def __init__(
        self,
        it_max: int = 2,
        seed: int = 0,
        null_levels: tuple[float, ...] = (-1.0, 0.0, 1.0),
        **planner_kwargs,
    ) -> None:
        super().__init__()
        self.it_max = _check_int("it_max", it_max, 1)
        self.seed = _check_int("seed", seed, 0)
        self.null_levels = tuple(float(v) for v in null_levels)
        allowed = set(inspect.signature(RandomizedPlanner).parameters) - {
            "task",
            "theta0",
            "it_max",
            "seed",
        }
        unknown = set(planner_kwargs) - allowed
        if unknown:
            raise ValueError(
                f"unknown planner arguments {sorted(unknown)}; allowed: {sorted(allowed)}"
            )
        self.planner_kwargs = dict(planner_kwargs)
        self.result: PlannerResult | None = None

    def reset(self, env) -> None:
        if extended_decisions(env):
            from baselines.search import decision_planner

            extra = set(self.planner_kwargs) - {"retries", "max_frontier"}
            if extra:
                raise ValueError(
                    f"planner arguments {sorted(extra)} do not apply to an env with further "
                    "decisions (only retries and max_frontier)"
                )
            self.result = decision_planner(
                env, self.it_max, self.seed, self.null_levels, **self.planner_kwargs
            )
            self.n_evaluations = self.result.n_evaluations
            self.planned_cost = self.result.cost if self.result.found else None
            self._set_actions(self.result.actions)
            return
        kwargs = {"min_segment": env.min_segment, "settings": env.solver_settings}
        kwargs.update(self.planner_kwargs)
        planner = RandomizedPlanner(
            env.task, it_max=self.it_max, seed=self.seed, theta0=env.grasp.theta, **kwargs
        )
        self.result = planner.plan()
        self.n_evaluations = self.result.n_evaluations
        self.planned_cost = self.result.cost if self.result.found else None
        ends = [*self.result.switch_times, env.task.t_goal] if self.result.found else []
        self._set_plan(self.result.modes, ends, env)


@dataclass
class ExhaustiveResult:
    """Outcome of :func:`exhaustive_search`.

    Attributes:
        found: Whether some sequence reached ``t_goal``.
        modes: Requested canonical mode per segment of the cheapest sequence.
        end_modes: Mode at each segment's end (after contact events).
        switch_times: Its switching times (``t_goal`` excluded), on the grid.
        cost: Its planned cost, eq. 31 (``inf`` when none was found).
        segment_costs: Cost per segment.
        grid: The grid step [s].
        n_evaluations: :func:`wag_gym.solve_segment` calls.
        n_prechecks: :func:`wag_gym.check_feasibility` calls (once per prefix and mode).
        n_precheck_rejects: Modes the pre-check rejected (for every end time at once).
        n_feasible_prefixes: Feasible partial sequences reached (tree nodes, root excluded).
        n_pruned_by_bound: Feasible segments dropped because the prefix cost already reached the
            best complete cost.
        complete: False when ``max_evaluations`` stopped the search (then ``cost`` is only an
            upper bound of the grid optimum).
        wall_time: Wall time of the search [s].
        plan: The cheapest sequence's segments joined (None if none was found).
    """

    found: bool
    modes: list[str]
    end_modes: list[str]
    switch_times: list[float]
    cost: float
    segment_costs: list[float]
    grid: float
    n_evaluations: int
    n_prechecks: int
    n_precheck_rejects: int
    n_feasible_prefixes: int
    n_pruned_by_bound: int
    complete: bool
    wall_time: float
    plan: PlanResult | None = field(default=None, repr=False)

    def summary(self) -> dict:
        """JSON-serialisable fields (no arrays)."""
        return {
            **found_plan_fields(self),
            "grid": self.grid,
            "n_evaluations": self.n_evaluations,
            "n_prechecks": self.n_prechecks,
            "n_precheck_rejects": self.n_precheck_rejects,
            "n_feasible_prefixes": self.n_feasible_prefixes,
            "n_pruned_by_bound": self.n_pruned_by_bound,
            "complete": self.complete,
            "wall_time": self.wall_time,
        }


def exhaustive_search(
    task: TaskParams,
    theta0: np.ndarray,
    grid: float = TIME_GRID,
    min_segment: float = 0.1,
    max_segments: int = 10,
    torque_limit: float = math.inf,
    settings: SolverSettings | None = None,
    forces: bool = True,
    max_evaluations: int | None = 200_000,
    mode_filter: Callable[[ContactMode], bool] | None = None,
    first_found: bool = False,
    observer: Callable[[str, float, float, PlanResult | None, object], None] | None = None,
) -> ExhaustiveResult:
    """The cheapest mode sequence with switching times on a grid (exact branch and bound).

    Segments start and end on the grid points ``k grid`` (``k = 0 .. t_goal / grid``), the object
    follows the rest-to-rest segments of eq. 29-30 between the nominal poses there, and the hand
    state carries over (contacts never break). From every feasible prefix (a partial sequence
    ending at ``k grid``) each mode of the contacts present that satisfies the counting
    conditions (22)-(23) is tried, pre-checked once with :func:`wag_gym.check_feasibility`
    (22)-(28) and, with ``forces``, eq. 32 at rest (as the environment does at ``t_j``), then
    solved to every later grid point, longest first. A failing segment prunes all its
    extensions; each feasible prefix's end state is computed once and shared by all its
    extensions (depth-first, so the memory is one state per level). Since every segment cost is
    >= 0, a prefix whose cost already reaches the best complete cost is dropped: the result is
    the exact optimum of eq. 31 over all sequences on the grid (unless ``max_evaluations``
    stops the search: ``complete=False``). Ties keep the first found.

    Args:
        task: Task parameters.
        theta0: Initial joint angles (the grasp).
        grid: Grid step [s]; must divide ``t_goal`` and be >= ``min_segment``.
        min_segment: Shortest segment allowed [s] (the environment's).
        max_segments: Most segments (the environment's ``max_decisions``).
        torque_limit: Segments with a planned torque above it are infeasible [N m].
        settings: Solver settings.
        forces: Include eq. 32 at rest in the pre-check (the environment's ``mask_forces``).
        max_evaluations: Budget of :func:`wag_gym.solve_segment` calls (None: unbounded).
        mode_filter: Only modes for which it returns True are tried (None: every mode), e.g.
            the rolling-only sequences of the reachable-set study.
        first_found: Stop at the first sequence that reaches ``t_goal`` (reachability, not the
            optimum; ``complete`` stays True).
        observer: Called as ``observer(mode, t_start, t_end, segment, report)`` for every
            pre-check rejection (``segment`` None, ``t_end`` = ``t_start``, ``report`` the
            :class:`~wag_gym.mechanics.feasibility.FeasibilityReport`) and every solved segment
            (``report`` None); for the failing conditions of a search.

    Returns:
        The :class:`ExhaustiveResult`.

    Raises:
        ValueError: for a grid that does not divide ``t_goal`` or is shorter than
            ``min_segment``, or bad counts.
    """
    start = time.perf_counter()
    grid = _check_grid("grid", grid, task.t_goal)
    if grid < min_segment - 1e-12:
        raise ValueError(f"grid={grid} must be >= min_segment={min_segment}")
    max_segments = _check_int("max_segments", max_segments, 1)
    if max_evaluations is not None:
        max_evaluations = _check_int("max_evaluations", max_evaluations, 1)
    settings = settings or SolverSettings()
    n = int(round(task.t_goal / grid))
    times = [task.t_goal if k == n else round(k * grid, 12) for k in range(n + 1)]
    stats = dict.fromkeys(("evals", "pre", "rej", "prefixes", "bound"), 0)
    best: dict = {"cost": math.inf, "path": None}
    stopped = False
    mode_lists: dict[tuple[int, ...], list[ContactMode]] = {}

    def candidates(contacts: tuple[int, ...]) -> list[ContactMode]:
        if contacts not in mode_lists:
            mode_lists[contacts] = [
                m
                for m in modes_for_contacts(contacts)
                if counting_condition(m.codes) == 0 and (mode_filter is None or mode_filter(m))
            ]
        return mode_lists[contacts]

    def expand(k: int, theta, theta_dot, contacts, cost: float, path: list) -> None:
        nonlocal stopped
        q = nominal_pose(task.q_start, task.q_goal, task.t_goal, times[k])
        last = len(path) + 1 >= max_segments  # the final decision must reach t_goal
        for mode in candidates(contacts):
            stats["pre"] += 1
            report = check_feasibility(
                task, q, theta, mode, theta_dot=theta_dot, settings=settings, forces=forces
            )
            if not report.feasible:
                stats["rej"] += 1
                if observer is not None:
                    observer(str(mode), times[k], times[k], None, report)
                continue
            for kk in range(n, k, -1):
                if last and kk != n:
                    break
                if max_evaluations is not None and stats["evals"] >= max_evaluations:
                    stopped = True
                    return
                stats["evals"] += 1
                seg = solve_segment(
                    task,
                    mode,
                    times[k],
                    times[kk],
                    theta,
                    theta_dot,
                    settings,
                    segment_index=len(path),
                )
                if observer is not None:
                    observer(str(mode), times[k], times[kk], seg, None)
                if not segment_ok(seg, torque_limit):
                    continue
                total = cost + seg.cost
                if total >= best["cost"]:
                    stats["bound"] += 1
                    continue
                stats["prefixes"] += 1
                step = [*path, (str(mode), seg.modes[-1], kk, seg)]
                if kk == n:
                    best["cost"], best["path"] = total, step
                    if first_found:
                        stopped = True
                        return
                else:
                    end = ContactMode(seg.modes[-1])
                    expand(kk, seg.theta[-1], seg.theta_dot[-1], end.contacts, total, step)
                    if stopped:
                        return

    theta0 = np.asarray(theta0, dtype=float)
    expand(0, theta0, np.zeros(4), tuple(task.initial_contacts), 0.0, [])
    path = best["path"] or []
    plan = None
    if path:
        from wag_gym.mechanics.inverse import concatenate_results

        plan = concatenate_results(
            [p[3] for p in path],
            tuple(p[0] for p in path),
            tuple(times[p[2]] for p in path[:-1]),
        )
    return ExhaustiveResult(
        found=bool(path),
        modes=[p[0] for p in path],
        end_modes=[p[1] for p in path],
        switch_times=[times[p[2]] for p in path[:-1]],
        cost=best["cost"],
        segment_costs=[p[3].cost for p in path],
        grid=grid,
        n_evaluations=stats["evals"],
        n_prechecks=stats["pre"],
        n_precheck_rejects=stats["rej"],
        n_feasible_prefixes=stats["prefixes"],
        n_pruned_by_bound=stats["bound"],
        complete=not stopped or (first_found and bool(path)),
        wall_time=time.perf_counter() - start,
        plan=plan,
    )


class ExhaustivePolicy(_ReplayPolicy):
    """The cheapest plan on a time grid, replayed.

    On an environment with today's decisions (``event_rule="join"``, no ``redundancy``, no
    ``switch_on_move``) the search is :func:`exhaustive_search` on the inverse problem; on an
    environment with further decisions it is :func:`baselines.search.decision_search` on the
    environment itself, which branches at touches over every mode of the new contact set, over
    ``null_levels`` for the redundant modes, and switches on the move when the env does.

    Args:
        grid: Grid step [s] (default 0.25 s: 8 slots on the 2 s task).
        max_evaluations: Budget of inverse-problem evaluations per task (None: unbounded).
        null_levels: Levels of the null-space parameter tried on an env with ``redundancy``.
        fractions: Instead of the grid, these switching fractions of the time left (largest
            first as given; :func:`~baselines.search.decision_search`'s ``fractions``): the
            cheapest plan over the actions of an encoding with time bins, e.g. ``(1, 0.75, 0.5,
            0.25, 0)`` with ``null_levels`` ``(-1, 0, 1)`` for ``DiscreteActions`` with 5 bins
            and 3 levels, the bound the agents of that encoding are cloned from
            (:func:`experiments.agent_limits.encoding_plan`).
        rehearse: Keep only plans that also reach the goal when rehearsed in a nominal PyBullet
            world of the task (:class:`baselines.search.Rehearsal`: the simulator in the loop,
            on any env through :func:`~baselines.search.decision_search`): the cheapest plan on
            the grid that PyBullet executes, not the model's cheapest.

    Attributes:
        result: The last :class:`ExhaustiveResult` or :class:`~baselines.search.DecisionPlan`
            (None before a reset).
        n_rehearsals: PyBullet rehearsals of the last reset (0 without ``rehearse``).
    """

    name = "exhaustive"

    def __init__(
        self,
        grid: float = TIME_GRID,
        max_evaluations: int | None = 200_000,
        null_levels: tuple[float, ...] = (-1.0, 0.0, 1.0),
        rehearse: bool = False,
        fractions: tuple[float, ...] | None = None,
    ) -> None:
        super().__init__()
        if not isinstance(rehearse, (bool, np.bool_)):
            raise ValueError(f"rehearse must be True or False, got {rehearse!r}")
        from baselines.search import check_fractions

        checked = check_fractions(fractions)
        self.fractions = None if checked is None else tuple(checked)
        self.rehearse = bool(rehearse)
        self.n_rehearsals = 0
        self.grid = _check_grid("grid", grid)
        self.max_evaluations = (
            None if max_evaluations is None else _check_int("max_evaluations", max_evaluations, 1)
        )
        self.null_levels = tuple(float(v) for v in null_levels)
        self.result = None

    def reset(self, env) -> None:
        if self.rehearse or self.fractions is not None or extended_decisions(env):
            from baselines.search import Rehearsal, decision_search

            with Rehearsal(env) if self.rehearse else contextlib.nullcontext() as rehearsal:
                self.result = decision_search(
                    env,
                    self.grid,
                    self.null_levels,
                    max_evaluations=self.max_evaluations,
                    verify=rehearsal,
                    fractions=self.fractions,
                )
            self.n_rehearsals = rehearsal.n_rehearsals if rehearsal is not None else 0
            self._set_actions(self.result.actions)
        else:
            self.result = exhaustive_search(
                env.task,
                env.grasp.theta,
                grid=self.grid,
                min_segment=env.min_segment,
                max_segments=env.max_decisions,
                torque_limit=env.torque_limit,
                settings=env.solver_settings,
                forces=env.mask_forces,
                max_evaluations=self.max_evaluations,
            )
            ends = [*self.result.switch_times, env.task.t_goal] if self.result.found else []
            self._set_plan(self.result.modes if self.result.found else [], ends, env)
        self.n_evaluations = self.result.n_evaluations
        self.planned_cost = self.result.cost if self.result.found else None


class GuidedPolicy(_ReplayPolicy):
    """A trained agent guiding a small depth-first search of the model: the agent with lookahead.

    At reset, :func:`baselines.search.decision_search` on the env's model-physics planning copy,
    with the agent's own actions as the children of every decision state, most probable first
    (:meth:`~wag_gym.evaluation.sb3.SB3Policy.action_ranking`): the agent's action, and when
    the model refuses it or its continuation misses the goal, the agent's next most probable
    one, depth first, until a plan reaches the goal in the model or ``max_evaluations``
    segments are solved; the plan is then replayed. A budget of the plan's length is the agent
    alone when its own plan succeeds. Without a plan within the budget the agent acts alone.

    With ``top_k``, only the agent's ``top_k`` most probable actions are tried at each decision
    state: a beam over the agent's choices, so that the budget goes deeper into the agent's
    likelier plans instead of across its unlikely actions near the top of the tree.

    With ``improve`` (and ``first_found`` False), the branch and bound stops ``improve`` segments
    after its first plan: ``max_evaluations`` is the budget of finding a plan, ``improve`` that
    of making it cheaper. The first plan is the first-found search's, so the result is never
    dearer than it.

    With ``order="discrepancy"``, the search walks the agent's actions by limited discrepancy
    search (:func:`~baselines.search.decision_search`'s ``order``): the agent's own plan, then
    the plans whose actions' ranks sum to one (its second choice at one decision), then to two,
    ... so that a small budget reaches plans the agent nearly chose anywhere along the episode,
    instead of spending itself under the agent's first action.

    With ``replan``, the search runs again at every decision, from the env's current state, and
    only the first action of its plan is taken: receding horizon. In closed loop
    (``feedback="closed"`` or ``"fallback"``) that state is the one PyBullet measured, so each
    decision answers what the world did, as :class:`RecedingHorizonPolicy` does with the
    planner; ``max_evaluations`` is then the budget of each decision's search.

    With ``fallback``, a search that finds no plan within ``max_evaluations`` is followed by a
    second one of at most ``fallback`` segments whose first decision is each of the other
    modes the agent allows at the start: the agent's most probable action of each allowed mode
    but its first choice's, in the agent's order, and below them the agent's actions as
    before. The first search spends its budget on the agent's likelier plans, and those start
    with the agent's first mode; where every such start fails (a task that must begin sliding,
    say) the second reaches the starts the agent ranks too low for the budget. The plan is the
    second search's; the segments of both count in ``n_evaluations``, and a task the first
    search solves costs nothing more.

    With ``zero_decision``, the zero-decision plan (:class:`FixedPolicy`: all contacts rolling on
    ``zero_decision`` equal segments) is acted out in the model before the search, within its
    budget, and where it reaches the goal it is the branch and bound's first incumbent
    (:func:`~baselines.search.decision_search`'s ``incumbent``): the search keeps it unless
    the agent's actions find a cheaper plan, and prunes every prefix dearer than it. The
    agent's time bins need not contain its switching times (four equal segments switch at a
    third of the time left, between two bins). With ``improve`` too, the incumbent is the first
    plan: where it reaches the goal the search stops ``improve`` segments after it.

    With ``rehearse``, a plan counts only when it also reaches the goal rehearsed in a nominal
    PyBullet world of the task (:class:`baselines.search.Rehearsal`, as
    :class:`ExhaustivePolicy`'s ``rehearse``): a model plan that PyBullet does not execute is
    dropped and the search goes on. Each rehearsal replays a whole episode in PyBullet, so the
    decision time grows with the plans rejected.

    Args:
        agent: A policy with ``action_ranking(obs, env)`` (a deterministic discrete
            ``MaskablePPO`` of :func:`~wag_gym.evaluation.sb3.load_agent`, or an
            :class:`~wag_gym.evaluation.sb3.AgentEnsemble` of them) and ``act``.
        max_evaluations: Segments the search may solve per episode, >= 1.
        first_found: Replay the first plan found; else the cheapest found within the budget
            (branch and bound over the agent's actions).
        rehearse: Keep only plans that PyBullet executes to the goal in a nominal world.
        top_k: Actions tried per decision state, the most probable first (None: every allowed
            action; 1: the agent's own plan only).
        replan: Search again from the current state at every decision (receding horizon).
        improve: With ``first_found`` False, segments solved after the first plan in search
            of a cheaper one, >= 0 (None: up to ``max_evaluations``).
        order: ``"depth"`` (depth first) or ``"discrepancy"`` (limited discrepancy search).
        fallback: Segments of the second search over the other first modes when the first
            finds no plan, >= 1 (None: no second search).
        zero_decision: Segments of the zero-decision incumbent, >= 1 (None: no incumbent).

    Attributes:
        result: The last :class:`~baselines.search.DecisionPlan` (None before a reset).
        results: With ``replan``, every decision's plan of the episode.
        n_rehearsals: PyBullet rehearsals of the last reset (0 without ``rehearse``).
    """

    def __init__(
        self,
        agent,
        max_evaluations: int = 20,
        first_found: bool = True,
        rehearse: bool = False,
        top_k: int | None = None,
        replan: bool = False,
        improve: int | None = None,
        order: str = "depth",
        fallback: int | None = None,
        zero_decision: int | None = None,
    ) -> None:
        from baselines.search import check_order

        super().__init__()
        if not callable(getattr(agent, "action_ranking", None)):
            raise ValueError(
                f"GuidedPolicy needs an agent with action_ranking(obs, env), got "
                f"{type(agent).__name__}"
            )
        flags = (("first_found", first_found), ("rehearse", rehearse), ("replan", replan))
        for key, value in flags:
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"{key} must be True or False, got {value!r}")
        if rehearse and replan:
            raise ValueError(
                "rehearse and replan exclude each other: a rehearsal replays a whole plan from "
                "the episode's start, a re-plan starts from the current state"
            )
        self.agent = agent
        self.max_evaluations = _check_int("max_evaluations", max_evaluations, 1)
        self.first_found = bool(first_found)
        self.rehearse = bool(rehearse)
        self.replan = bool(replan)
        self.top_k = None if top_k is None else _check_int("top_k", top_k, 1)
        if improve is not None and self.first_found:
            raise ValueError(
                "improve bounds the branch and bound after its first plan: it needs "
                f"first_found=False, got improve={improve!r} with first_found=True"
            )
        self.improve = None if improve is None else _check_int("improve", improve, 0)
        self.order = check_order(order)
        self.fallback = None if fallback is None else _check_int("fallback", fallback, 1)
        self.zero_decision = (
            None if zero_decision is None else _check_int("zero_decision", zero_decision, 1)
        )
        self.n_rehearsals = 0
        kind = "rehearsed lookahead" if self.rehearse else "lookahead"
        beam = "" if self.top_k is None else f" (top {self.top_k})"
        beam += ", re-planned" if self.replan else ""
        beam += f", improving {self.improve}" if self.improve is not None else ""
        beam += ", discrepancy order" if self.order == "discrepancy" else ""
        beam += f", fallback {self.fallback}" if self.fallback is not None else ""
        beam += f", zero-decision {self.zero_decision}" if self.zero_decision is not None else ""
        self.name = f"{getattr(agent, 'name', 'agent')} + {kind} {self.max_evaluations}{beam}"
        self.result = None
        self.results: list = []

    def _search(self, env):
        """The agent-guided search from ``env``'s current state (a DecisionPlan), and with
        ``fallback`` the second search over the other first modes when it finds none."""
        from baselines.search import Rehearsal, decision_search

        def ranking(twin) -> list:
            return self.agent.action_ranking(twin.observe(), twin)[: self.top_k]

        with Rehearsal(env) if self.rehearse else contextlib.nullcontext() as rehearsal:
            search = {
                "first_found": self.first_found,
                "ranking": ranking,
                "verify": rehearsal,
                "improve": self.improve,
                "order": self.order,
            }
            incumbent = None if self.zero_decision is None else FixedPolicy(self.zero_decision)
            result = decision_search(
                env, max_evaluations=self.max_evaluations, incumbent=incumbent, **search
            )
            if self.fallback is not None and not result.found:
                first = result
                result = decision_search(
                    env, max_evaluations=self.fallback, root_ranking=self._other_modes, **search
                )
                result.n_evaluations += first.n_evaluations
                result.n_refused += first.n_refused
                result.n_rejected += first.n_rejected
                result.wall_time += first.wall_time
        self.n_rehearsals = rehearsal.n_rehearsals if rehearsal is not None else 0
        return result

    def _other_modes(self, twin) -> list:
        """The agent's most probable action of each allowed mode but its first choice's, in
        its order: the first decisions of the ``fallback`` search."""
        ranked = self.agent.action_ranking(twin.observe(), twin)
        seen = {int(ranked[0][0])} if ranked else set()
        others = []
        for action in ranked:
            if int(action[0]) not in seen:
                seen.add(int(action[0]))
                others.append(action)
        return others

    def reset(self, env) -> None:
        self.agent.reset(env)
        self.results = []
        self.n_evaluations = 0
        self.planned_cost = None
        if not self.replan:
            self.result = self._search(env)
            self._set_actions(self.result.actions)
            self.n_evaluations = self.result.n_evaluations
            self.planned_cost = self.result.cost if self.result.found else None

    def act(self, obs: np.ndarray, env) -> NativeAction:
        if self.replan:
            self.result = self._search(env)
            self.results.append(self.result)
            self.n_evaluations += self.result.n_evaluations
            if self.result.found:
                if self.planned_cost is None:
                    self.planned_cost = self.result.cost  # what the first plan expected
                return self.result.actions[0]
            return self.agent.act(obs, env)
        if self.result.found:
            return super().act(obs, env)
        return self.agent.act(obs, env)


class RecedingHorizonPolicy(Policy):
    """The randomized planner re-planning from the current state at every decision.

    At every decision :func:`baselines.search.decision_planner` (the paper's randomized planner,
    section 4.2, on the env's own decisions) plans from the env's current state to ``t_goal`` on
    :meth:`~wag_gym.envs.WholeArmGraspEnv.planning_copy`, and only the plan's first decision is
    executed: receding horizon. With ``feedback="closed"`` the state is the one PyBullet
    measured, so the plan answers what the world did (model-plant mismatch included); with the
    open loop it is the model's. Each plan is a function of ``seed`` and the state. When a plan
    finds nothing, the next decision of the last plan found is executed if the env admits its
    mode now (the open-loop continuation); else the current mode (all-rolling or the first
    allowed mode if it is refused) is held for the shortest segment, ``min_segment``, and the
    next decision re-plans from there; at a stopping touch the join rule's mode
    (:func:`answer_touch`).

    Args:
        it_max: Generations of subgoals of each plan (the paper's ``it_max``).
        seed: The planner's seed at every decision.
        null_levels: Levels of the null-space parameter tried on an env with ``redundancy``.
        retries: Redraws of a switching time with no feasible mode (``decision_planner``).
        max_frontier: Subgoals expanded per step at most (``decision_planner``).
        max_segment: None (default): execute the plan's whole first segment. Else execute at
            most ``max_segment`` seconds of it, in its mode, and re-plan there: more frequent
            feedback in closed loop, at the cost of a stop at that extra switch (eq. 30) and a
            plan more per episode. A first segment that ends at a touch is cut the same way.

    Attributes:
        results: The :class:`~baselines.search.DecisionPlan` of every decision of the episode.
    """

    name = "receding"

    def __init__(
        self,
        it_max: int = 10,
        seed: int = 0,
        null_levels: tuple[float, ...] = (-1.0, 0.0, 1.0),
        retries: int = 20,
        max_frontier: int | None = 16,
        max_segment: float | None = None,
    ) -> None:
        super().__init__()
        if max_segment is not None and not (
            isinstance(max_segment, (int, float))
            and not isinstance(max_segment, bool)
            and math.isfinite(max_segment)
            and max_segment > 0
        ):
            raise ValueError(f"max_segment must be None or a time > 0 [s], got {max_segment!r}")
        self.max_segment = None if max_segment is None else float(max_segment)
        self.it_max = _check_int("it_max", it_max, 1)
        self.seed = _check_int("seed", seed, 0)
        self.null_levels = tuple(float(v) for v in null_levels)
        self.retries = _check_int("retries", retries, 0)
        self.max_frontier = (
            None if max_frontier is None else _check_int("max_frontier", max_frontier, 1)
        )
        self.results: list = []

    def reset(self, env) -> None:
        self.results = []
        self._tail: list[NativeAction] = []
        self.n_evaluations = 0
        self.planned_cost = None

    def act(self, obs: np.ndarray, env) -> NativeAction:
        from baselines.search import decision_planner

        plan = decision_planner(
            env, self.it_max, self.seed, self.null_levels, self.retries, self.max_frontier
        )
        self.results.append(plan)
        self.n_evaluations += plan.n_evaluations
        if plan.found:
            if self.planned_cost is None:
                self.planned_cost = plan.cost  # what the first plan expected for the episode
            self._tail = list(plan.actions[1:])
            return self._cut(plan, env)
        if self._tail:  # the last plan's next decision, if the env admits its mode now
            action = self._tail.pop(0)
            if not env.mode_refusal(decode_mode(int(action[0]), env.contacts))[0]:
                return action
            self._tail = []
        if env.continuing:
            return answer_touch(env)
        # hold the course for the shortest segment (the final-segment rule stretches it to
        # t_goal near the end) and re-plan from where it leads
        hold = env.mode if not env.mode_refusal(env.mode)[0] else _rolling_or_first(env)
        return native_action(env, hold, env.t + env.min_segment)

    def _cut(self, plan, env) -> NativeAction:
        """The plan's first action, its segment cut to ``max_segment`` (then the rest of the
        plan no longer follows it)."""
        action = plan.actions[0]
        end = plan.starts[1] if len(plan.starts) > 1 else env.task.t_goal
        if self.max_segment is None or env.continuing or end <= env.t + self.max_segment + 1e-9:
            return action
        self._tail = []
        mode = decode_mode(int(action[0]), env.contacts)
        return native_action(env, mode, env.t + self.max_segment, null_level(action))


#: Policy kinds by name (the ``kind`` of a benchmark config entry).
POLICY_KINDS: dict[str, Callable[..., Policy]] = {
    "random": RandomPolicy,
    "fixed": FixedPolicy,
    "greedy": GreedyPolicy,
    "planner": PlannerPolicy,
    "exhaustive": ExhaustivePolicy,
    "receding": RecedingHorizonPolicy,
}


def make_policy(kind: str, name: str | None = None, **params) -> Policy:
    """Build a baseline by kind (:data:`POLICY_KINDS`) with its parameters.

    Args:
        kind: One of ``random``, ``fixed``, ``greedy``, ``planner``, ``exhaustive``,
            ``receding``.
        name: Name shown in tables (default the kind).
        **params: Constructor arguments of the policy class.

    Returns:
        The policy.

    Raises:
        ValueError: for an unknown kind or parameter.
    """
    if kind not in POLICY_KINDS:
        raise ValueError(f"unknown baseline kind {kind!r}: expected one of {sorted(POLICY_KINDS)}")
    cls = POLICY_KINDS[kind]
    try:
        policy = cls(**params)
    except TypeError as exc:
        raise ValueError(f"bad parameters {sorted(params)} for baseline {kind!r}: {exc}") from None
    if name is not None:
        policy.name = str(name)
    return policy
