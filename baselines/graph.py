"""Contact-mode transition graph of the randomized planner (section 4.2, figs. 7, 8 and 10).

A node is a *subgoal*: a switching time ``t_j`` with the hand state reached there, the contact
mode of the segment that ended at ``t_j`` and the cumulative cost (eq. 31) of the path from the
root. An edge joins a subgoal at ``t_j`` to one at ``t_j+1`` reached by solving the inverse
problem on ``[t_j, t_j+1]`` for one mode (eq. 29-30); it carries the switching order (1 for the
first segment, 2 for the second, ...: the figures on the edges of the paper's fig. 10) and the
segment's cost ``int_{t_j}^{t_j+1} P dt``.

Graphs and the paper's figure 10
--------------------------------
All generations of the planner go into one :class:`TransitionGraph` with a single root (the
initial state at ``t = 0``). Every path from the root starts with one of the modes allowed at
``t = 0``; the paper's "three contact mode transition graphs" (fig. 10 (a)-(c)) are read as the
sub-graphs below the root grouped by that first mode (``R1R2``, ``R1S2``, ``S1R2``), which
:meth:`TransitionGraph.transition_graphs` returns. The graph is a tree: a subgoal reached again
from the same parent by the same mode and switching time is the same subgoal and is reused, not
duplicated.

>>> import numpy as np
>>> g = TransitionGraph(t_goal=2.0)
>>> root = g.add_root(np.zeros(4), np.zeros(4), (1, 3))
>>> a = g.add_child(root.id, 2.0, "-R-R", "-R-R", np.ones(4), np.zeros(4), 105.8)
>>> [n.id for n in g.min_cost_path()], g.check_costs()
([0, 1], [])
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from wag_gym.modes import ContactMode

__all__ = ["Subgoal", "Edge", "TransitionGraph"]

#: Two switching times closer than this [s] are the same time (the planner's times lie on the
#: ``task.dt`` grid, 1 ms by default).
TIME_TOL = 1e-9


@dataclass
class Subgoal:
    """A node of the graph: the manipulation system's state at a switching time.

    Attributes:
        id: Node id (0 for the root, then in creation order).
        t: Switching time ``t_j`` [s].
        mode: Canonical mode requested on the segment that ended at ``t_j`` (None for the root).
        mode_end: Mode active at ``t_j``: ``mode`` extended by the links that touched the object
            during the segment (contact events). None for the root.
        theta: Joint angles at ``t_j``, shape (4,).
        theta_dot: Joint velocities at ``t_j``, shape (4,).
        contacts: Links in contact at ``t_j`` (those of ``mode_end``; the initial contacts at the
            root).
        cost: Cumulative cost (eq. 31) from the root to this subgoal.
        parent: Parent id (None for the root).
        depth: Number of segments from the root: the switching order of the incoming edge.
        segment_cost: Cost of the incoming segment (0 for the root).
        events: Contact events of the incoming segment, as plain dicts.
        iteration: The planner generation (0-based) that created the node.
        children: Ids of the children, in creation order.
    """

    id: int
    t: float
    mode: str | None
    mode_end: str | None
    theta: np.ndarray
    theta_dot: np.ndarray
    contacts: tuple[int, ...]
    cost: float
    parent: int | None
    depth: int
    segment_cost: float = 0.0
    events: tuple[dict, ...] = ()
    iteration: int = 0
    children: list[int] = field(default_factory=list)

    @property
    def is_root(self) -> bool:
        return self.parent is None


@dataclass(frozen=True)
class Edge:
    """A segment of the graph: parent subgoal at ``t_j`` to child subgoal at ``t_j+1``.

    Attributes:
        source: Parent id.
        target: Child id.
        order: Switching order: 1 for the segment starting at ``t = 0``, 2 for the next, ...
        cost: The segment's cost ``int tau^T tau dt`` (eq. 31).
        mode: Canonical mode requested on the segment.
    """

    source: int
    target: int
    order: int
    cost: float
    mode: str


class TransitionGraph:
    """Subgoals and segments of the randomized planner (section 4.2).

    Args:
        t_goal: The goal time; nodes at ``t_goal`` are goal nodes.
    """

    def __init__(self, t_goal: float) -> None:
        t_goal = float(t_goal)
        if not math.isfinite(t_goal) or t_goal <= 0.0:
            raise ValueError(f"t_goal must be a finite time > 0, got {t_goal!r}")
        self.t_goal = t_goal
        self.nodes: list[Subgoal] = []
        self.edges: list[Edge] = []
        self._edge_to: dict[int, Edge] = {}

    # ----------------------------------------------------------------------------- building
    @property
    def n_nodes(self) -> int:
        """Number of subgoals, the root included."""
        return len(self.nodes)

    @property
    def root(self) -> Subgoal:
        if not self.nodes:
            raise ValueError("the graph has no root yet: call add_root first")
        return self.nodes[0]

    def add_root(
        self,
        theta: np.ndarray,
        theta_dot: np.ndarray,
        contacts: Sequence[int],
        t: float = 0.0,
    ) -> Subgoal:
        """Add the root: the initial state at ``t`` (default 0) with the initial contacts.

        Args:
            theta: Initial joint angles, shape (4,).
            theta_dot: Initial joint velocities, shape (4,) (zero: at rest, eq. 30).
            contacts: Links touching the object.
            t: Start time.

        Returns:
            The root subgoal (id 0).

        Raises:
            ValueError: if the graph already has a root.
        """
        if self.nodes:
            raise ValueError("the graph already has a root")
        node = Subgoal(
            id=0,
            t=float(t),
            mode=None,
            mode_end=None,
            theta=np.array(theta, dtype=float),
            theta_dot=np.array(theta_dot, dtype=float),
            contacts=tuple(sorted(int(k) for k in contacts)),
            cost=0.0,
            parent=None,
            depth=0,
        )
        self.nodes.append(node)
        return node

    def add_child(
        self,
        parent: int,
        t: float,
        mode: ContactMode | str,
        mode_end: ContactMode | str,
        theta: np.ndarray,
        theta_dot: np.ndarray,
        segment_cost: float,
        events: Sequence[dict] = (),
        iteration: int = 0,
    ) -> Subgoal:
        """Add a subgoal at ``t`` reached from ``parent`` by a feasible segment.

        Args:
            parent: Parent id.
            t: The child's switching time ``t_j+1`` (> the parent's).
            mode: Mode requested on the segment.
            mode_end: Mode at the segment's end (with the contact events).
            theta: Joint angles at ``t``.
            theta_dot: Joint velocities at ``t``.
            segment_cost: The segment's cost (eq. 31), >= 0.
            events: Contact events of the segment (plain dicts).
            iteration: The planner generation creating the node.

        Returns:
            The new subgoal; its cumulative cost is the parent's plus ``segment_cost``.

        Raises:
            ValueError: for an unknown parent, a time not after the parent's, or a negative or
                non-finite cost.
        """
        if not 0 <= parent < len(self.nodes):
            raise ValueError(f"unknown parent id {parent!r} (graph has {len(self.nodes)} nodes)")
        p = self.nodes[parent]
        t = float(t)
        if not t > p.t + TIME_TOL or t > self.t_goal + TIME_TOL:
            raise ValueError(
                f"a child's time must lie in (t_parent={p.t}, t_goal={self.t_goal}], got {t}"
            )
        segment_cost = float(segment_cost)
        if not math.isfinite(segment_cost) or segment_cost < 0.0:
            raise ValueError(f"segment_cost must be finite and >= 0, got {segment_cost!r}")
        mode_s = str(ContactMode.parse(mode))
        end = ContactMode.parse(mode_end)
        node = Subgoal(
            id=len(self.nodes),
            t=t,
            mode=mode_s,
            mode_end=str(end),
            theta=np.array(theta, dtype=float),
            theta_dot=np.array(theta_dot, dtype=float),
            contacts=end.contacts,
            cost=p.cost + segment_cost,
            parent=p.id,
            depth=p.depth + 1,
            segment_cost=segment_cost,
            events=tuple(dict(e) for e in events),
            iteration=int(iteration),
        )
        self.nodes.append(node)
        p.children.append(node.id)
        edge = Edge(p.id, node.id, node.depth, segment_cost, mode_s)
        self.edges.append(edge)
        self._edge_to[node.id] = edge
        return node

    # ------------------------------------------------------------------------------ queries
    def is_goal(self, node: Subgoal) -> bool:
        """Whether ``node`` is at ``t_goal``."""
        return abs(node.t - self.t_goal) <= TIME_TOL

    def goal_nodes(self) -> list[Subgoal]:
        """The subgoals reaching ``t_goal`` (all leaves: nothing is expanded past the goal)."""
        return [n for n in self.nodes if self.is_goal(n)]

    def path_to(self, node_id: int) -> list[Subgoal]:
        """The subgoals from the root to ``node_id``, root first."""
        path = []
        node: Subgoal | None = self.nodes[node_id]
        while node is not None:
            path.append(node)
            node = None if node.parent is None else self.nodes[node.parent]
        return path[::-1]

    def path_edges(self, node_id: int) -> list[Edge]:
        """The edges from the root to ``node_id``, in switching order."""
        return [self._edge_to[n.id] for n in self.path_to(node_id)[1:]]

    def min_cost_goal(self) -> Subgoal | None:
        """The goal node of least cumulative cost (eq. 31); ties go to the earliest node."""
        goals = self.goal_nodes()
        if not goals:
            return None
        return min(goals, key=lambda n: (n.cost, n.id))

    def min_cost_path(self) -> list[Subgoal]:
        """The subgoals from the root to the cheapest goal node (eq. 31), root first.

        The cost of a path is the sum of its edges' segment costs
        ``f_cost = sum_j int_{t_j}^{t_j+1} P dt`` (eq. 31), stored on each node as ``cost``.

        Returns:
            The path, or an empty list when no subgoal reached ``t_goal``.
        """
        best = self.min_cost_goal()
        return [] if best is None else self.path_to(best.id)

    def transition_graphs(self) -> dict[str, list[int]]:
        """The paper's separate transition graphs (fig. 10): node ids grouped by first mode.

        Returns:
            For each mode of a segment starting at the root, the ids of the subgoals below it
            (in creation order). The root itself belongs to every graph and is not listed.
        """
        out: dict[str, list[int]] = {}
        for n in self.nodes[1:]:
            first = self.path_to(n.id)[1]
            out.setdefault(str(first.mode), []).append(n.id)
        return out

    def check_costs(self, rtol: float = 1e-12) -> list[str]:
        """Check that every node's cumulative cost is the sum of its path's edge costs (eq. 31).

        Args:
            rtol: Relative tolerance.

        Returns:
            One message per inconsistent node or edge (empty when consistent).
        """
        problems = []
        for n in self.nodes:
            if n.is_root:
                if n.cost != 0.0:
                    problems.append(f"root cost {n.cost} != 0")
                continue
            edge = self._edge_to.get(n.id)
            if edge is None or edge.source != n.parent or edge.order != n.depth:
                problems.append(f"node {n.id}: incoming edge {edge} does not match the node")
                continue
            if edge.cost != n.segment_cost:
                problems.append(f"node {n.id}: edge cost {edge.cost} != {n.segment_cost}")
            total = sum(e.cost for e in self.path_edges(n.id))
            if abs(total - n.cost) > rtol * max(abs(n.cost), 1.0):
                problems.append(f"node {n.id}: path edges sum to {total}, node cost {n.cost}")
        return problems

    # ------------------------------------------------------------------------------- export
    def to_dict(self) -> dict:
        """A plain, JSON-serialisable form for plotting.

        Returns:
            ``{"t_goal", "n_nodes", "nodes": [...], "edges": [...], "goal_nodes": [...],
            "min_cost_path": [...], "graphs": {first mode: [ids]}}``. Each node has ``id``, ``t``,
            ``mode`` (canonical string of the incoming segment, None for the root), ``mode_end``,
            ``contacts``, ``cost`` (cumulative), ``segment_cost``, ``parent``, ``depth``,
            ``iteration``, ``events``, ``theta``, ``theta_dot``; each edge ``source``, ``target``,
            ``order`` (switching order), ``label`` (the order as text, as on fig. 10's edges),
            ``cost`` and ``mode``.
        """
        nodes = [
            {
                "id": n.id,
                "t": n.t,
                "mode": n.mode,
                "mode_end": n.mode_end,
                "contacts": list(n.contacts),
                "cost": n.cost,
                "segment_cost": n.segment_cost,
                "parent": n.parent,
                "depth": n.depth,
                "iteration": n.iteration,
                "events": [dict(e) for e in n.events],
                "theta": n.theta.tolist(),
                "theta_dot": n.theta_dot.tolist(),
            }
            for n in self.nodes
        ]
        edges = [
            {
                "source": e.source,
                "target": e.target,
                "order": e.order,
                "label": str(e.order),
                "cost": e.cost,
                "mode": e.mode,
            }
            for e in self.edges
        ]
        return {
            "t_goal": self.t_goal,
            "n_nodes": self.n_nodes,
            "nodes": nodes,
            "edges": edges,
            "goal_nodes": [n.id for n in self.goal_nodes()],
            "min_cost_path": [n.id for n in self.min_cost_path()],
            "graphs": self.transition_graphs(),
        }

    def to_json(self, **kwargs) -> str:
        """:meth:`to_dict` as a JSON string (``kwargs`` go to :func:`json.dumps`)."""
        return json.dumps(self.to_dict(), **kwargs)
