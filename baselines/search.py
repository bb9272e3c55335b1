"""Searches over the environment's own decisions: contact events, redundancy, motion.

Two searches share the machinery below: :func:`decision_search` (exhaustive, on a time grid)
and :func:`decision_planner` (the paper's randomized planner, section 4.2, on the same
decisions).

:func:`decision_search` is the branch and bound of :func:`baselines.policies.exhaustive_search`
run on the environment itself (its model-physics :meth:`planning_copy`) instead of on the bare
inverse problem, so that it branches wherever the environment offers a decision:

* with ``event_rule="decide"`` a touch ends the segment, and the search tries **every** mode of
  the new contact set that :meth:`~wag_gym.envs.WholeArmGraspEnv.mode_refusal` admits (2SR, 3S,
  4S, and the "joins, the others keep theirs" mode among them), each continuing the stopped
  segment's polynomial;
* with ``redundancy=True`` it tries each level of ``null_levels`` for the modes with a
  one-dimensional null space of ``J_A`` (RS, 3S: ``2 n_R + n_S = 3``), and 0 for the others;
* with ``switch_on_move=True`` the object keeps moving through the interior switches and a
  refused S->R switch is pruned like any infeasible mode.

The node of the search is the environment's state (:meth:`~wag_gym.envs.WholeArmGraspEnv.snapshot`),
its children are the native actions (mode, switching time on the grid, null-space level), and a
child is expanded when its :meth:`step` succeeds. Because the env judges every segment, a plan
found here is, by construction, a plan the environment accepts; a policy replays its actions.
Every segment cost is >= 0, so a prefix whose cost reaches the best complete cost is dropped: the
result is the optimum over the decisions on the grid (``first_found=False``) unless the
evaluation budget stops the search (``complete=False``). Ties keep the first found; the order is
canonical mode index, then the switching time longest first, then the null levels as given. With
``ranking`` the children are a policy's actions in its own order instead (the agent with
lookahead, :class:`baselines.policies.GuidedPolicy`). The tree is walked depth first, or with
``order="discrepancy"`` by limited discrepancy search: the plans that depart least from the
children's order first, which is where a small budget finds what a policy nearly chose.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from wag_gym.evaluation.policy import NativeAction, Policy, native_action, null_level
from wag_gym.modes import ContactMode, decode_mode, mode_index

__all__ = [
    "DecisionPlan", "Rehearsal", "SEARCH_ORDERS", "check_fractions", "check_order",
    "decision_search", "decision_planner", "redundant",
]  # fmt: skip

#: How :func:`decision_search` walks its tree: depth first, or limited discrepancy search.
SEARCH_ORDERS = ("depth", "discrepancy")


@dataclass
class DecisionPlan:
    """The result of :func:`decision_search`.

    Attributes:
        found: Whether some sequence of decisions reaches the goal.
        actions: The native actions of the best plan, in order (replay them on the env).
        modes: Their modes (canonical text).
        starts: The env's time at each decision [s] (after a touch: the touch time).
        null_motions: The null-space level of each decision (0 where not redundant).
        touches: Decisions that ended at a touch (``event_rule="decide"``).
        cost: Planned cost of the best plan (eq. 31; ``inf`` if none).
        n_evaluations: Segments solved (calls of ``env.step`` past the mode check).
        n_refused: Modes refused at a decision state by ``mode_refusal``.
        n_rejected: Complete plans that ``verify`` rejected (0 without it).
        complete: False when the budget stopped the search before it was exhausted.
        wall_time: Wall time [s].
    """

    found: bool
    actions: list[NativeAction] = field(default_factory=list)
    modes: list[str] = field(default_factory=list)
    starts: list[float] = field(default_factory=list)
    null_motions: list[float] = field(default_factory=list)
    touches: int = 0
    cost: float = math.inf
    n_evaluations: int = 0
    n_refused: int = 0
    n_rejected: int = 0
    complete: bool = True
    wall_time: float = 0.0

    @property
    def switch_times(self) -> list[float]:
        """The interior decision times (``starts[1:]``) [s]."""
        return self.starts[1:]


class Rehearsal:
    """Whole plans replayed in a nominal PyBullet world of the env's episode: a ``verify`` of
    :func:`decision_search` that keeps only plans PyBullet executes to the goal.

    The world is :meth:`~wag_gym.envs.WholeArmGraspEnv.rehearsal_copy`: the env's arguments,
    task and grasp, the nominal plant. A plan passes when its actions, replayed from the
    episode's start, end the episode with ``info["is_success"]``.

    A context manager: ``with Rehearsal(env) as verify: decision_search(env, verify=verify)``
    closes the world at the end.

    Args:
        env: The native environment, reset (its task and grasp are rehearsed).

    Attributes:
        n_rehearsals: Plans replayed so far.
        n_passed: Of them, the plans that reached the goal.
    """

    def __init__(self, env) -> None:
        env = getattr(env, "unwrapped", env)
        self._world = env.rehearsal_copy()
        self._options = {"task": env.task, "grasp": env.grasp}
        self.n_rehearsals = 0
        self.n_passed = 0

    def __call__(self, actions: list[NativeAction]) -> bool:
        self.n_rehearsals += 1
        self._world.reset(options=self._options)
        success = False
        for action in actions:
            _, _, terminated, _, info = self._world.step(action)
            if terminated:
                success = bool(info["is_success"])
                break
        self.n_passed += success
        return success

    def close(self) -> None:
        """Close the PyBullet world."""
        self._world.close()

    def __enter__(self) -> Rehearsal:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def redundant(mode: ContactMode) -> bool:
    """Whether ``mode`` leaves a one-dimensional null space of ``J_A`` (``2 n_R + n_S = 3``:
    RS, 3S), where the ``null_motion`` parameter acts."""
    return 2 * mode.n_rolling + mode.n_sliding == 3


def _check_levels(null_levels: Sequence[float]) -> list[float]:
    try:
        levels = [float(v) for v in null_levels]
    except (TypeError, ValueError):
        raise ValueError(f"null_levels must be numbers in [-1, 1], got {null_levels!r}") from None
    if not levels or any(not (math.isfinite(v) and -1.0 <= v <= 1.0) for v in levels):
        raise ValueError(f"null_levels must be numbers in [-1, 1], got {list(null_levels)!r}")
    return levels


def check_fractions(fractions) -> list[float] | None:
    """:func:`decision_search`'s ``fractions``: None, or a non-empty list, tuple or array of
    numbers in [0, 1] (as floats, in the order given).

    Raises:
        ValueError: naming the bad value.
    """
    if fractions is None:
        return None
    values = list(fractions) if isinstance(fractions, (list, tuple, np.ndarray)) else None
    if not values or any(
        isinstance(u, bool)
        or not isinstance(u, (int, float, np.integer, np.floating))
        or not 0.0 <= u <= 1.0
        for u in values
    ):
        raise ValueError(
            f"fractions must be None or a non-empty sequence of numbers in [0, 1], got "
            f"{fractions!r}"
        )
    return [float(u) for u in values]


def check_order(order) -> str:
    """:func:`decision_search`'s ``order``: one of :data:`SEARCH_ORDERS`.

    Raises:
        ValueError: naming the bad value.
    """
    if not isinstance(order, str) or order not in SEARCH_ORDERS:
        raise ValueError(f"order must be one of {SEARCH_ORDERS}, got {order!r}")
    return order


def _plan_of(path: list, cost: float, stats: dict) -> DecisionPlan:
    """The :class:`DecisionPlan` of a path of ``(action, mode, start, level, touched)``."""
    return DecisionPlan(
        found=True,
        actions=[p[0] for p in path],
        modes=[p[1] for p in path],
        starts=[p[2] for p in path],
        null_motions=[p[3] for p in path],
        touches=sum(p[4] for p in path),
        cost=cost,
        n_evaluations=stats["evals"],
        n_refused=stats["refused"],
    )


def _admitted_modes(env, stats: dict, observer=None) -> list[ContactMode]:
    """The modes the env admits now, in mask order.

    ``action_masks()`` is exact when some mode is feasible; when none is, it marks every counted
    mode instead (so that maskable agents have an action). One refusal check of the first marked
    mode tells the two apart; only then is each marked mode refused, counted in
    ``stats["refused"]`` and reported to ``observer`` as in :func:`decision_search`.
    """
    modes = [decode_mode(int(i), env.contacts) for i in np.flatnonzero(env.action_masks())]
    if not modes or not env.mode_refusal(modes[0])[0]:
        return modes
    for mode in modes:
        why, code = env.mode_refusal(mode)
        stats["refused"] += 1
        if observer is not None:
            info = {"failure": why, "failure_code": int(code), "failure_time": env.t}
            observer(str(mode), env.t, env.t, {**info, "failure_link": -1})
    return []


def _fraction_action(env, mode: ContactMode, frac: float, level: float) -> NativeAction:
    """The native action of ``mode`` at switching fraction ``frac`` (float32, as an encoding
    gives it)."""
    index, params = native_action(env, mode, env.task.t_goal, level)
    params[0] = np.float32(frac)
    return index, params


def _grid_times(env, grid: float) -> list[float]:
    """The next switching times on the grid, longest first (``t_goal`` first)."""
    T = env.task.t_goal
    n = int(round(T / grid))
    first = env.t + env.min_segment - 1e-9
    times = [T] + [round(k * grid, 12) for k in range(n - 1, 0, -1)]
    return [t for t in times if t >= first]


def decision_search(
    env,
    grid: float = 0.25,
    null_levels: Sequence[float] = (0.0,),
    max_evaluations: int | None = 200_000,
    first_found: bool = False,
    observer: Callable[[str, float, float, dict], None] | None = None,
    on_state: Callable[[object], None] | None = None,
    on_children: Callable[[object, list], None] | None = None,
    fractions: Sequence[float] | None = None,
    verify: Callable[[list[NativeAction]], bool] | None = None,
    ranking: Callable[[object], list[NativeAction]] | None = None,
    improve: int | None = None,
    order: str = "depth",
    root_ranking: Callable[[object], list[NativeAction]] | None = None,
    incumbent: Policy | None = None,
) -> DecisionPlan:
    """The cheapest sequence of the environment's decisions on a time grid (branch and bound).

    Args:
        env: The native environment, reset (any physics: the search runs on its
            :meth:`~wag_gym.envs.WholeArmGraspEnv.planning_copy`, from its current state).
        grid: Switching times on ``k grid`` [s]; must divide ``t_goal``.
        fractions: Instead of the grid, these switching fractions of the action (``u`` in
            [0, 1] of the time left, largest first as given): the switching times an encoding
            with time bins can reach (``DiscreteActions``:
            :func:`~wag_gym.envs.encodings.bin_fractions`), so that the search is the optimum
            over that encoding's actions.
        null_levels: Levels of ``null_motion`` in [-1, 1] tried for redundant modes (used when
            ``env.redundancy``).
        max_evaluations: Budget of solved segments (None: unbounded).
        first_found: Stop at the first plan that reaches the goal (reachability).
        improve: With ``first_found`` False, at most this many further segments are solved
            after the first plan is found, in search for a cheaper one (None: up to
            ``max_evaluations``; 0 is ``first_found``): ``max_evaluations`` bounds the search
            for a plan, ``improve`` the branch and bound's improvement of it.
        observer: Called as ``observer(mode, t_start, t_end, info)`` for every refused mode
            (``t_end`` = ``t_start``, ``info`` with ``failure``, ``failure_code``,
            ``failure_time`` and ``failure_link`` = -1) and every failed step (``info`` the
            step's info, with the same keys).
        on_state: Called as ``on_state(env)`` with the search's env at every decision state it
            expands, before its children (for statistics; it must not change the env's state).
        on_children: Called as ``on_children(env, evaluated)`` when the search leaves a decision
            state it expanded, with the search's env back at that state and ``evaluated`` the
            ``(action, info)`` of every child it solved there, in search order (``info`` the
            step's: ``failure_code`` 0 for a feasible segment); the data a critic of the
            decisions learns from (:mod:`agents.critic`). It must not change the env's state.
        verify: Called as ``verify(actions)`` with every complete plan that would become the
            best; the plan counts only when it returns True (e.g. a :class:`Rehearsal` in
            PyBullet), else it is dropped and counted in ``n_rejected``. Its actions start
            from the env's current state.
        ranking: Instead of the grid (or ``fractions``) and ``null_levels``, the children of a
            decision state are ``ranking(env)``'s native actions in its order (a policy's
            actions, most probable first: :class:`baselines.policies.GuidedPolicy`), those of
            modes the env does not admit dropped; the search is then over the ranker's actions.
        order: How the tree is walked. ``"depth"``: depth first, each child's subtree before
            the next child. ``"discrepancy"``: limited discrepancy search (Harvey and Ginsberg,
            1995), in passes: a child's rank among its siblings (0 for the first) is its
            discrepancy, and pass ``d`` walks the paths whose discrepancies sum to at most
            ``d``, for d = 0, 1, 2, ... until a pass is not limited by ``d``. Pass 0 is the
            first child all the way down (with a ranking, the policy's own plan); the budget
            then goes to the plans that leave the ranking's first choice least, wherever in
            the tree, instead of into the first child's subtree. Each child is solved once
            (later passes reuse it) and counts once against ``max_evaluations``; unbounded, the
            result is the depth-first one's cost. The hooks hear each state at its first
            expansion (``on_state``) and each child when it is solved (``on_children``, per
            visit of its parent).
        root_ranking: With ``ranking``, the children of the start state are
            ``root_ranking(env)``'s native actions instead of ``ranking``'s (e.g. other first
            decisions than the ranker's: :class:`baselines.policies.GuidedPolicy`'s
            ``fallback``); below it, ``ranking``'s.
        incumbent: A policy (``reset(env)``, ``act(obs, env)``: a :mod:`baselines.policies`
            baseline, e.g. the zero-decision :class:`~baselines.policies.FixedPolicy`) acted out
            from the start state before the search, its segments counted against
            ``max_evaluations``. When it reaches the goal (and ``verify`` accepts it) its plan
            is the best from the outset, so the bound prunes every prefix dearer than it; the
            search returns it unless it finds a cheaper plan (ties keep it).

    Returns:
        The :class:`DecisionPlan`.

    Raises:
        ValueError: for a grid that does not divide ``t_goal``, a null level outside [-1, 1],
            a budget < 1, an ``improve`` < 0, an unknown ``order`` or a ``root_ranking``
            without ``ranking``.
    """
    start = time.perf_counter()
    env = getattr(env, "unwrapped", env)
    T = env.task.t_goal
    if not (isinstance(grid, (int, float)) and math.isfinite(grid) and grid > 0):
        raise ValueError(f"grid must be a finite time > 0 [s], got {grid!r}")
    if abs(T / grid - round(T / grid)) > 1e-9:
        raise ValueError(f"grid={grid} must divide t_goal={T} into whole slots")
    levels = _check_levels(null_levels)
    fractions = check_fractions(fractions)
    if max_evaluations is not None and (
        isinstance(max_evaluations, bool) or not isinstance(max_evaluations, int)
    ):
        raise ValueError(f"max_evaluations must be a positive integer, got {max_evaluations!r}")
    if max_evaluations is not None and max_evaluations < 1:
        raise ValueError(f"max_evaluations must be a positive integer, got {max_evaluations!r}")
    if improve is not None and (
        isinstance(improve, bool) or not isinstance(improve, int) or improve < 0
    ):
        raise ValueError(f"improve must be an integer >= 0 or None, got {improve!r}")
    check_order(order)
    if root_ranking is not None and ranking is None:
        raise ValueError("root_ranking replaces ranking's first decision: it needs a ranking")
    if not env.redundancy:
        levels = [0.0]
    twin = env.planning_copy()
    stats = {"evals": 0, "refused": 0, "rejected": 0, "limit": max_evaluations}
    best: dict = {"cost": math.inf, "path": None}
    stopped = False

    def children(root: bool):
        """``(mode, action, level, t_end)`` of the current state's children, in search order
        (``root``: the start state's); ``t_end`` is what ``observer`` is told a failed step ends
        at: a time, ``"now"`` (the env's time after the step: a stopped segment continued) or
        None (``info["switch_time"]``)."""
        admitted = _admitted_modes(twin, stats, observer)
        if ranking is not None:
            allowed = {mode_index(m): m for m in admitted}
            ranker = root_ranking if root and root_ranking is not None else ranking
            for action in ranker(twin):
                if int(action[0]) in allowed:
                    now = "now" if twin.continuing else None
                    yield allowed[int(action[0])], action, null_level(action), now
            return
        if twin.continuing:
            times = [None]
        elif fractions is not None:
            times = list(dict.fromkeys(fractions))
        else:
            times = _grid_times(twin, grid)
        for mode in admitted:
            for t_next in times:
                for level in levels if redundant(mode) else [0.0]:
                    if fractions is not None and t_next is not None:  # t_next is a fraction
                        yield mode, _fraction_action(twin, mode, t_next, level), level, None
                    elif t_next is None:
                        yield mode, native_action(twin, mode, T, level), level, "now"
                    else:
                        yield mode, native_action(twin, mode, t_next, level), level, t_next

    def exhausted() -> bool:
        return stats["limit"] is not None and stats["evals"] >= stats["limit"]

    def solve(mode, action, t0: float, t_end, evaluated: list) -> tuple[bool, bool]:
        """Step one child from the twin's current state: ``(feasible, terminated)``."""
        stats["evals"] += 1
        _, _, terminated, _, info = twin.step(action)
        evaluated.append((action, info))
        if info["failure_code"] and observer is not None:
            if t_end is None:
                t_end = info["switch_time"]
            observer(str(mode), t0, twin.t if t_end == "now" else t_end, info)
        return not info["failure_code"], terminated

    def reach(step: list, cost: float) -> bool:
        """A complete plan cheaper than the best: kept unless ``verify`` rejects it."""
        nonlocal stopped
        if verify is not None and not verify([p[0] for p in step]):
            stats["rejected"] += 1
            return False
        if best["path"] is None and improve is not None:
            limit = stats["evals"] + improve
            stats["limit"] = limit if max_evaluations is None else min(limit, max_evaluations)
        best["cost"], best["path"] = cost, step
        if first_found:
            stopped = True
        return True

    def expand(path: list) -> None:
        """Depth first: every child of the current state, each subtree before the next child."""
        nonlocal stopped
        state = twin.snapshot()
        t0 = twin.t
        if on_state is not None:
            on_state(twin)
        evaluated: list = []
        try:
            for mode, action, level, t_end in list(children(not path)):
                if exhausted():
                    stopped = True
                    return
                feasible, terminated = solve(mode, action, t0, t_end, evaluated)
                if feasible and twin.episode_cost < best["cost"]:
                    step = [*path, (action, str(mode), t0, level, twin.continuing)]
                    if terminated:
                        reach(step, twin.episode_cost)
                    else:
                        expand(step)
                twin.restore(state)
                if stopped:
                    return
        finally:
            if on_children is not None and evaluated:
                on_children(twin, evaluated)

    # discrepancy order: decision states by their key (the ranks of the children that lead
    # there) with snapshot, time and children; solved children by key as [cost (None:
    # infeasible or rejected), terminated, continuing]
    nodes: dict[tuple, dict] = {}
    solved: dict[tuple, list] = {}
    limited = False

    def visit(key: tuple, path: list, allowance: int) -> None:
        """Discrepancy order: the children of state ``key`` whose ranks sum, along the path from
        the root, to at most the pass's allowance (``allowance`` is what is left of it)."""
        nonlocal stopped, limited
        node = nodes[key]
        if node["children"] is None:  # first visit; later passes restore only to solve
            twin.restore(node["state"])
            if on_state is not None:
                on_state(twin)
            node["children"] = list(children(not key))
        evaluated: list = []
        try:
            for rank, (mode, action, level, t_end) in enumerate(node["children"]):
                if rank > allowance:
                    limited = True
                    return
                child = (*key, rank)
                if child not in solved:
                    if exhausted():
                        stopped = True
                        return
                    twin.restore(node["state"])
                    feasible, terminated = solve(mode, action, node["t"], t_end, evaluated)
                    cost = twin.episode_cost if feasible else None
                    solved[child] = [cost, terminated, twin.continuing]
                    if feasible and not terminated:
                        nodes[child] = {"state": twin.snapshot(), "t": twin.t, "children": None}
                    elif feasible and cost < best["cost"]:
                        step = [*path, (action, str(mode), node["t"], level, twin.continuing)]
                        if not reach(step, cost):
                            solved[child][0] = None  # rejected once is rejected for good
                        if stopped:
                            return
                cost, terminated, touched = solved[child]
                if cost is None or terminated or cost >= best["cost"]:
                    continue
                visit(child, [*path, (action, str(mode), node["t"], level, touched)],
                      allowance - rank)  # fmt: skip
                if stopped:
                    return
        finally:
            if on_children is not None and evaluated:
                twin.restore(node["state"])
                on_children(twin, evaluated)

    def act_out(policy: Policy) -> None:
        """The incumbent: ``policy``'s decisions from the start state until a segment fails,
        the goal is reached (the best plan so far) or the budget ends; then back to the start."""
        state = twin.snapshot()
        policy.reset(twin)
        path: list = []
        for _ in range(twin.max_decisions):
            if exhausted():
                break
            t0 = twin.t
            action = policy.act(twin.observe(), twin)
            mode = decode_mode(int(action[0]), twin.contacts)
            if twin.mode_refusal(mode)[0]:
                stats["refused"] += 1
                break
            feasible, terminated = solve(mode, action, t0, None, [])
            if not feasible:
                break
            path.append((action, str(mode), t0, null_level(action), twin.continuing))
            if terminated:
                reach(path, twin.episode_cost)
                break
        twin.restore(state)

    if incumbent is not None:
        act_out(incumbent)  # with first_found, a plan it finds ends the search
    if not stopped and order == "depth":
        expand([])
    elif not stopped:
        nodes[()] = {"state": twin.snapshot(), "t": twin.t, "children": None}
        allowance = 0
        while True:  # passes of a growing allowance, until one is not limited by it
            limited = False
            visit((), [], allowance)
            if stopped or not limited:
                break
            allowance += 1
    if best["path"]:
        plan = _plan_of(best["path"], best["cost"], stats)
    else:
        plan = DecisionPlan(found=False, n_evaluations=stats["evals"], n_refused=stats["refused"])
    plan.n_rejected = stats["rejected"]
    plan.complete = not stopped or (first_found and plan.found)
    plan.wall_time = time.perf_counter() - start
    return plan


def decision_planner(
    env,
    it_max: int = 2,
    seed: int = 0,
    null_levels: Sequence[float] = (0.0,),
    retries: int = 20,
    max_frontier: int | None = 16,
) -> DecisionPlan:
    """The paper's randomized planner (section 4.2, figs. 5-8) on the environment's decisions.

    The subgoals are environment states (:meth:`~wag_gym.envs.WholeArmGraspEnv.snapshot`). From
    a subgoal a next switching time is drawn uniformly on ``[t + min_segment, t_goal]`` (on the
    ``task.dt`` grid, with the final-segment rule), and every mode the env admits there (times
    ``null_levels`` for the redundant modes) is stepped; each success is a child subgoal
    (fig. 7). When none succeeds, the time is redrawn up to ``retries`` times. At a stopping
    touch (``event_rule="decide"``) no time is drawn: the children are the modes of the new
    contact set, each continuing the stopped segment (the branching the paper's "contacts never
    break" planner does not have). The frontier grows to ``t_goal`` (fig. 8), at most
    ``max_frontier`` subgoals per step (a random subset); this generation is repeated ``it_max``
    times from the root, re-using every segment already stepped (same subgoal, mode, level and
    end time), and the cheapest plan of eq. 31 over all goal subgoals is returned. It is a
    function of ``seed``. With today's decisions it draws from the same distribution as
    :class:`baselines.planner.RandomizedPlanner` but is a separate implementation: the
    paper's reproduction uses that one.

    Args:
        env: The native environment, reset (searched on its :meth:`planning_copy`).
        it_max: Generations of subgoals (the paper's ``it_max``), >= 1.
        seed: Seed of ``numpy.random.default_rng``.
        null_levels: Levels of ``null_motion`` tried for redundant modes (with ``redundancy``).
        retries: Redraws of the switching time after a draw with no feasible mode, >= 0.
        max_frontier: Subgoals expanded per step at most (None: all), >= 1.

    Returns:
        The :class:`DecisionPlan` (``complete`` is always True).

    Raises:
        ValueError: for a bad count or null level.
    """
    start = time.perf_counter()
    env = getattr(env, "unwrapped", env)
    for name, value, low in (("it_max", it_max, 1), ("seed", seed, 0), ("retries", retries, 0)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    if max_frontier is not None and (
        isinstance(max_frontier, bool) or not isinstance(max_frontier, int) or max_frontier < 1
    ):
        raise ValueError(f"max_frontier must be an integer >= 1 or None, got {max_frontier!r}")
    levels = _check_levels(null_levels) if env.redundancy else [0.0]
    rng = np.random.default_rng(seed)
    twin = env.planning_copy()
    T, dt, dmin = twin.task.t_goal, twin.task.dt, twin.min_segment
    # node id -> (state, path); path entries (action, mode, start, level, touched)
    nodes: dict[int, tuple[dict, list]] = {0: (twin.snapshot(), [])}
    children: dict[tuple, int | None] = {}  # (node, mode index, level, t_next) -> child or None
    goals: list[tuple[float, list]] = []
    stats = {"evals": 0, "refused": 0}

    def draw(t: float) -> float:
        lo, hi = t + dmin, T
        t_next = T if lo >= hi else round(rng.uniform(lo, hi) / dt) * dt
        t_next = min(max(t_next, lo), T)
        return T if T - t_next < dmin else t_next

    def expand(node_id: int) -> list[int]:
        state, path = nodes[node_id]
        twin.restore(state)
        admitted = _admitted_modes(twin, stats)
        continuing, t0 = twin.continuing, twin.t
        tried: set[float] = set()
        for _ in range(1 + retries):
            t_next = T if continuing else draw(t0)
            if t_next in tried:
                continue
            tried.add(t_next)
            out = []
            for mode in admitted:
                for level in levels if redundant(mode) else [0.0]:
                    key = (node_id, mode.text, level, t_next)
                    if key not in children:
                        twin.restore(state)
                        stats["evals"] += 1
                        action = native_action(twin, mode, t_next, level)
                        _, _, terminated, _, info = twin.step(action)
                        child = None
                        if not info["failure_code"]:
                            step = [*path, (action, str(mode), t0, level, twin.continuing)]
                            if terminated:
                                goals.append((twin.episode_cost, step))
                            else:
                                child = len(nodes)
                                nodes[child] = (twin.snapshot(), step)
                        children[key] = child
                    if children[key] is not None:
                        out.append(children[key])
            if out or continuing:
                return out
        return []

    for _ in range(it_max):
        frontier = [0]
        while frontier:
            produced = [c for n in frontier for c in expand(n)]
            if max_frontier is not None and len(produced) > max_frontier:
                keep = np.sort(rng.choice(len(produced), max_frontier, replace=False))
                produced = [produced[i] for i in keep]
            frontier = produced
    plan = DecisionPlan(found=False, n_evaluations=stats["evals"], n_refused=stats["refused"])
    if goals:
        cost, path = min(goals, key=lambda g: g[0])
        plan = _plan_of(path, cost, stats)
    plan.wall_time = time.perf_counter() - start
    return plan
