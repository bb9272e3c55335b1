"""Figures of the paper's section 5 (matplotlib, Agg backend, PNG).

* :func:`plot_transition_graph` - the contact-mode transition graph of the randomized planner as
  in the paper's fig. 10: subgoals placed by time, labelled with their mode (the paper's alias
  such as ``R1R2`` where only second links touch, else the canonical string), edges labelled with
  the switching order, the minimum-cost path (eq. 31) highlighted; one panel per first mode
  (the paper's "three contact mode transition graphs").
* :func:`plot_snapshots` - snapshots of a plan as in fig. 11: links drawn thick when rolling,
  thin when sliding, dashed grey when free, and the ellipse, at the switching times and a few
  instants between. The hand frame has ``z`` pointing away from the palm, the direction of
  gravity; the panels draw ``+z`` downward so that gravity points down the page.
* :func:`plot_forces` - joint torques (planned, optionally executed), contact forces with the
  friction bound ``mu f_N`` (eq. 4) and slip velocities (eq. 19) against time.
* :func:`plot_planned_vs_executed` - planned against executed object trajectories of episodes
  side by side (open loop against closed loop under the same model-plant mismatch).

Link names: ``f1l1, f1l2, f2l1, f2l2`` (finger 1 at ``x = -palm/2``; links 0..3 of the
canonical mode string).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Ellipse  # noqa: E402

from baselines.graph import TransitionGraph  # noqa: E402
from wag_gym.export import write_episode_csv  # noqa: E402
from wag_gym.mechanics.hand import link_points  # noqa: E402
from wag_gym.mechanics.inverse import PlanResult, concatenate_results  # noqa: E402
from wag_gym.modes import ContactMode  # noqa: E402
from wag_gym.task import TaskParams  # noqa: E402

__all__ = [
    "LINK_NAMES",
    "mode_label",
    "plot_transition_graph",
    "draw_system",
    "snapshot_times",
    "plot_snapshots",
    "plot_forces",
    "episode_graph",
    "episode_figures",
    "plot_planned_vs_executed",
    "plot_versus_targets",
]

LINK_NAMES = ("f1l1", "f1l2", "f2l1", "f2l2")
_LINK_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red")
_MODE_STYLE = {
    "R": {"lw": 6.0, "color": "tab:blue", "ls": "-"},
    "S": {"lw": 1.8, "color": "tab:orange", "ls": "-"},
    "-": {"lw": 1.5, "color": "0.55", "ls": "--"},
}


def mode_label(mode: str | ContactMode | None, tex: bool = True) -> str:
    """The paper's name of a mode (``R1R2``, with subscripts if ``tex``) else its canonical text.

    Args:
        mode: The mode (None: the root, labelled ``start``).
        tex: Use mathtext subscripts (``R$_1$R$_2$``).

    Returns:
        The label.
    """
    if mode is None:
        return "start"
    m = ContactMode.parse(mode)
    name = m.paper_name
    if name is None:
        return m.text
    if not tex:
        return name
    return "".join(c if not c.isdigit() else f"$_{c}$" for c in name)


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


def _tree_layout(nodes: dict[int, dict], root: int, ids: set[int]) -> dict[int, float]:
    """y of each node: leaves on consecutive rows, parents at their children's mean."""
    y: dict[int, float] = {}
    counter = [0.0]
    children = {i: [c for c in nodes[i]["children"] if c in ids] for i in ids | {root}}

    def place(i: int) -> float:
        kids = children[i]
        if not kids:
            y[i] = counter[0]
            counter[0] += 1.0
        else:
            y[i] = float(np.mean([place(c) for c in kids]))
        return y[i]

    place(root)
    return y


def plot_transition_graph(
    graph: TransitionGraph | dict, path: str | Path, title: str | None = None
) -> Path:
    """Draw the contact-mode transition graph (the paper's fig. 10).

    Args:
        graph: A :class:`~baselines.graph.TransitionGraph` or its :meth:`to_dict`.
        path: Output PNG.
        title: Figure title.

    Returns:
        The path written.

    Raises:
        ValueError: for an empty graph.
    """
    d = graph.to_dict() if isinstance(graph, TransitionGraph) else graph
    if not d.get("nodes"):
        raise ValueError("the transition graph has no nodes")
    nodes = {n["id"]: dict(n, children=[]) for n in d["nodes"]}
    for e in d["edges"]:
        nodes[e["source"]]["children"].append(e["target"])
    best = set(d["min_cost_path"])
    best_edges = {(a, b) for a, b in zip(d["min_cost_path"], d["min_cost_path"][1:])}
    goals = set(d["goal_nodes"])
    groups = d["graphs"] or {"(no segment)": []}
    order = sorted(groups, key=lambda m: (m != "-R-R", m))
    heights = [max(2, len([i for i in groups[g] if not nodes[i]["children"]])) for g in order]
    fig, axes = plt.subplots(
        len(order),
        1,
        figsize=(11, 1.2 + 0.55 * sum(heights) + 0.6 * len(order)),
        gridspec_kw={"height_ratios": heights},
        squeeze=False,
    )
    for ax, first, panel in zip(axes[:, 0], order, "abcdefghij"):
        ids = set(groups[first])
        y = _tree_layout(nodes, 0, ids)
        for e in d["edges"]:
            a, b = e["source"], e["target"]
            if b not in ids:
                continue
            on = (a, b) in best_edges
            xa, xb = nodes[a]["t"], nodes[b]["t"]
            ax.plot(
                [xa, xb],
                [y[a], y[b]],
                color="crimson" if on else "0.6",
                lw=2.8 if on else 1.0,
                zorder=1,
            )
            ax.text(
                0.5 * (xa + xb),
                0.5 * (y[a] + y[b]),
                e["label"],
                fontsize=7,
                ha="center",
                va="center",
                color="crimson" if on else "0.35",
                bbox={"boxstyle": "circle,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8},
                zorder=2,
            )
        for i in ids | {0}:
            n = nodes[i]
            label = mode_label(n["mode"])
            if n["mode_end"] is not None and n["mode_end"] != n["mode"]:
                label += "\n\u2192" + mode_label(n["mode_end"])
            fc = "mistyrose" if i in best else ("honeydew" if i in goals else "white")
            ax.text(
                n["t"],
                y[i],
                label,
                fontsize=7.5,
                ha="center",
                va="center",
                zorder=3,
                bbox={
                    "boxstyle": "round,pad=0.25",
                    "fc": fc,
                    "ec": "crimson" if i in best else ("seagreen" if i in goals else "0.4"),
                    "lw": 1.4 if i in best else 0.8,
                },
            )
        ax.set_xlim(-0.12, d["t_goal"] + 0.12)
        ax.set_ylim(max(y.values()) + 0.7, min(y.values()) - 0.7)
        ax.set_yticks([])
        ax.axvline(d["t_goal"], color="seagreen", lw=0.8, ls=":")
        ax.set_title(f"({panel}) first segment {mode_label(first)}", fontsize=9, loc="left")
        ax.grid(axis="x", lw=0.3)
    axes[-1, 0].set_xlabel("switching time t [s]")
    cost = nodes[d["min_cost_path"][-1]]["cost"] if d["min_cost_path"] else math.nan
    fig.suptitle(
        (title or "Contact-mode transition graph")
        + f"\n{d['n_nodes']} subgoals, {len(goals)} at t_goal; red: min-cost path "
        f"(eq. 31) = {cost:.2f}; edge labels: switching order",
        fontsize=10,
    )
    fig.tight_layout()
    return _save(fig, path)


def draw_system(
    ax,
    task: TaskParams,
    q: np.ndarray,
    theta: np.ndarray,
    mode: str | ContactMode,
    contact_position: np.ndarray | None = None,
) -> None:
    """Draw the palm, the four links (style by contact mode) and the ellipse on ``ax``.

    Rolling links are thick blue, sliding links thin orange, free links dashed grey (the paper's
    fig. 11 draws rolling and sliding links thick and thin). Contact points are dots.

    Args:
        ax: Matplotlib axes (hand frame: ``x`` right; the caller orients ``z``).
        task: Task parameters (geometry).
        q: Object pose ``(x, z, phi)``.
        theta: Joint angles.
        mode: Contact mode at that instant.
        contact_position: Distance of each contact from its link's joint (NaN: none).
    """
    mode = ContactMode.parse(mode)
    pts = link_points(task.packed(), np.asarray(theta, dtype=float))
    h = 0.5 * task.palm_length
    ax.plot([-h - 0.03, h + 0.03], [0.0, 0.0], color="k", lw=5, solid_capstyle="butt")
    for k in range(4):
        style = _MODE_STYLE[mode.text[k]]
        ax.plot(
            pts[k, :, 0],
            pts[k, :, 1],
            color=style["color"],
            lw=style["lw"],
            ls=style["ls"],
            solid_capstyle="round",
            zorder=3,
        )
        ax.plot(*pts[k, 0], "o", color="k", ms=3, zorder=4)
        if contact_position is not None and mode.text[k] != "-":
            s = contact_position[k]
            if np.isfinite(s):
                d = (pts[k, 1] - pts[k, 0]) / np.linalg.norm(pts[k, 1] - pts[k, 0])
                c = pts[k, 0] + s * d
                ax.plot(*c, "o", color="crimson", ms=4, zorder=5)
    a, b = task.semi_axes
    ax.add_patch(
        Ellipse(
            (q[0], q[1]),
            2 * a,
            2 * b,
            angle=math.degrees(q[2]),
            fc="lightsteelblue",
            ec="navy",
            alpha=0.6,
            zorder=2,
        )
    )
    # the body x axis of the object (shows phi)
    ax.plot(
        [q[0], q[0] + a * math.cos(q[2])],
        [q[1], q[1] + a * math.sin(q[2])],
        color="navy",
        lw=0.8,
        zorder=2,
    )


def snapshot_times(plan: PlanResult, n_between: int = 1) -> list[float]:
    """The switching times of a plan (0 and ``t_end`` included) and ``n_between`` instants
    evenly spaced inside each segment.

    Args:
        plan: The plan.
        n_between: Instants per segment between its ends, >= 0.

    Returns:
        Sorted times.
    """
    if isinstance(n_between, bool) or not isinstance(n_between, int) or n_between < 0:
        raise ValueError(f"n_between must be an integer >= 0, got {n_between!r}")
    ends = [float(plan.t[0]), *plan.switch_times, float(plan.t[-1])]
    out = []
    for a, b in zip(ends, ends[1:]):
        out.append(a)
        out.extend(a + (b - a) * (i + 1) / (n_between + 1) for i in range(n_between))
    out.append(ends[-1])
    return out


def _row_at(plan: PlanResult, t: float) -> int:
    """The last row at or before ``t`` (at a switching time: the next segment's first row)."""
    return int(max(np.searchsorted(plan.t, t + 1e-9, side="right") - 1, 0))


def plot_snapshots(
    task: TaskParams,
    plan: PlanResult,
    path: str | Path,
    times: Sequence[float] | None = None,
    n_between: int = 1,
    title: str | None = None,
    columns: int = 4,
) -> Path:
    """Snapshots of a plan (the paper's fig. 11).

    Args:
        task: Task parameters.
        plan: The plan (e.g. a planner's chosen plan re-evaluated by :func:`wag_gym.evaluate_plan`).
        path: Output PNG.
        times: Instants to draw (default :func:`snapshot_times` with ``n_between``).
        n_between: Instants per segment besides the switching times (when ``times`` is None).
        title: Figure title.
        columns: Panels per row.

    Returns:
        The path written.

    Raises:
        ValueError: for an empty plan.
    """
    if len(plan.t) == 0:
        raise ValueError("the plan has no instants to draw")
    times = list(snapshot_times(plan, n_between) if times is None else times)
    cols = max(1, min(columns, len(times)))
    rows = math.ceil(len(times) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.0 * cols, 3.1 * rows), squeeze=False)
    switches = {round(t, 9) for t in (0.0, *plan.switch_times, float(plan.t[-1]))}
    for ax, t in zip(axes.ravel(), times):
        i = _row_at(plan, t)
        draw_system(ax, task, plan.q[i], plan.theta[i], plan.modes[i], plan.contact_position[i])
        ax.set_aspect("equal")
        ax.set_xlim(-0.42, 0.42)
        ax.set_ylim(0.55, -0.08)  # +z (gravity) downward
        ax.set_xticks([])
        ax.set_yticks([])
        mark = " (switch)" if round(float(plan.t[i]), 9) in switches else ""
        ax.set_title(f"t = {plan.t[i]:.3f} s{mark}\n{mode_label(plan.modes[i])}", fontsize=8)
    for ax in axes.ravel()[len(times) :]:
        ax.set_axis_off()
    seq = " \u2192 ".join(mode_label(m) for m in plan.mode_sequence)
    fig.suptitle(
        (title or "Snapshots")
        + f"\n{seq}; thick: rolling, thin: sliding, dashed: free; red dots: contacts; "
        "gravity (+z) points down the page",
        fontsize=9,
    )
    fig.tight_layout()
    return _save(fig, path)


def plot_forces(
    task: TaskParams,
    plan: PlanResult,
    path: str | Path,
    executed: Sequence | None = None,
    title: str | None = None,
) -> Path:
    """Joint torques, contact forces with the friction bound and slip velocities against time.

    Rows: (1) joint torques ``tau_1..4`` [N m] (planned solid; executed thin, if given);
    (2) normal forces ``f_N`` [N] per link in contact; (3) tangential forces ``f_T`` with the
    friction pyramid's bound ``+-mu f_N`` (eq. 4, dotted); (4) slip velocities ``v_T`` [m/s]
    (eq. 19). Switching times are dashed vertical lines.

    Args:
        task: Task parameters (each link's friction coefficient, ``link_friction``).
        plan: The plan.
        path: Output PNG.
        executed: Optional executions (objects with ``t`` of n instants and ``tau`` of n - 1
            rows, e.g. the :class:`~wag_gym.sim.executor.ExecutionResult` of each segment).
        title: Figure title.

    Returns:
        The path written.

    Raises:
        ValueError: for an empty plan.
    """
    if len(plan.t) == 0:
        raise ValueError("the plan has no instants to draw")
    t = plan.t
    in_contact = np.array([[c != "-" for c in m] for m in plan.modes])
    fig, axes = plt.subplots(4, 1, figsize=(10, 10), sharex=True)
    for j in range(4):
        axes[0].plot(t, plan.tau[:, j], color=_LINK_COLORS[j], lw=1.4, label=f"tau{j + 1} plan")
    if executed:
        for n, ex in enumerate(executed):
            if ex is None or len(ex.tau) == 0:
                continue
            for j in range(4):
                axes[0].plot(
                    ex.t[:-1],
                    ex.tau[:, j],
                    color=_LINK_COLORS[j],
                    lw=0.6,
                    alpha=0.7,
                    label=f"tau{j + 1} executed" if n == 0 else None,
                )
    axes[0].set_ylabel("joint torque [N m]")
    for k in range(4):
        if not in_contact[:, k].any():
            continue
        c = _LINK_COLORS[k]
        fn = np.where(in_contact[:, k], plan.f_n[:, k], np.nan)
        ft = np.where(in_contact[:, k], plan.f_t[:, k], np.nan)
        vt = np.where(in_contact[:, k], plan.slip_velocity[:, k], np.nan)
        axes[1].plot(t, fn, color=c, lw=1.4, label=f"f_N {LINK_NAMES[k]}")
        axes[2].plot(t, ft, color=c, lw=1.4, label=f"f_T {LINK_NAMES[k]}")
        mu = task.link_friction[k]  # the link's own coefficient (docs/modeling.md §4)
        axes[2].plot(t, mu * fn, color=c, lw=0.9, ls=":", label=f"\u00b1\u03bc f_N {LINK_NAMES[k]}")
        axes[2].plot(t, -mu * fn, color=c, lw=0.9, ls=":")
        axes[3].plot(t, vt, color=c, lw=1.4, label=f"v_T {LINK_NAMES[k]}")
    axes[1].set_ylabel("normal force f_N [N]")
    mus = sorted(set(task.link_friction))
    axes[2].set_ylabel(
        "tangential force f_T [N]\n(bound \u00b1\u03bc f_N, \u03bc = "
        + "/".join(f"{v:.3g}" for v in mus)
        + ")"
    )
    axes[3].set_ylabel("slip velocity v_T [m/s]")
    axes[3].set_xlabel("t [s]")
    for ax in axes:
        for s in plan.switch_times:
            ax.axvline(s, color="0.4", ls="--", lw=0.8)
        ax.grid(lw=0.3)
        handles, _ = ax.get_legend_handles_labels()
        if handles:
            ax.legend(fontsize=7, ncol=4, loc="best")
    seq = " \u2192 ".join(mode_label(m) for m in plan.mode_sequence)
    fig.suptitle(
        (title or "Torques, contact forces and slip velocities")
        + f"\n{seq}; planned cost (eq. 31) {plan.cost:.2f}",
        fontsize=10,
    )
    fig.tight_layout()
    return _save(fig, path)


def episode_graph(env) -> TransitionGraph:
    """The mode sequence of the episode just run in ``env`` as a one-path transition graph.

    One subgoal per executed segment (its end time, requested and final mode, joint state and
    cost), so that a policy's chosen sequence is drawn exactly like the planner's (fig. 10).

    Args:
        env: The environment after the episode (``unwrapped.segments``).

    Raises:
        ValueError: if the episode executed no segment.
    """
    base = env.unwrapped
    if not base.segments:
        raise ValueError("the episode executed no segment: reset and step the environment first")
    first = base.segments[0].plan
    graph = TransitionGraph(base.task.t_goal)
    graph.add_root(
        first.theta[0], first.theta_dot[0], base.task.initial_contacts, float(first.t[0])
    )
    for seg in base.segments:
        plan = seg.plan
        node = graph.add_child(
            graph.n_nodes - 1,
            float(plan.t[-1]),
            plan.mode_sequence[0],
            plan.modes[-1],
            plan.theta[-1],
            plan.theta_dot[-1],
            plan.cost,
            events=[e.as_dict() for e in plan.events],
        )
    assert node.id == graph.n_nodes - 1
    return graph


def episode_figures(
    env, result, out_dir: str | Path, label: str, suffix: str = "", trajectory: bool = True
) -> list[Path]:
    """Figures (a)-(c) and ``trajectory.csv`` of an episode just run in ``env``.

    Writes ``transition_graph{suffix}.png`` (the planner's graph, or with ``result=None`` the
    episode's own mode sequence, :func:`episode_graph`), ``snapshots{suffix}.png`` (the chosen
    plan re-evaluated by the model; with ``result=None`` the executed segments' plans),
    ``forces{suffix}.png`` (the executed segments' planned torques, forces and slip velocities,
    with the applied torques when executed in PyBullet) and ``trajectory{suffix}.csv``
    (:func:`wag_gym.export.write_episode_csv`).

    Args:
        env: The environment after the episode (its ``unwrapped.segments`` are drawn).
        result: The :class:`~baselines.planner.PlannerResult` of the episode's planner, or None
            for any other policy (an agent).
        out_dir: Output directory.
        label: Text added to the titles (task, policy settings).
        suffix: Added to the file names.
        trajectory: Also write ``trajectory{suffix}.csv`` (about 0.8 MB for a 2 s episode).

    Returns:
        The files written.
    """
    base = env.unwrapped
    out_dir = Path(out_dir)
    executed_plan = concatenate_results([s.plan for s in base.segments]) if base.segments else None
    graph = result.graph if result is not None else episode_graph(env)
    plan = result.plan if result is not None else executed_plan
    written = [plot_transition_graph(graph, out_dir / f"transition_graph{suffix}.png", label)]
    if plan is not None:
        written.append(
            plot_snapshots(
                base.task,
                plan,
                out_dir / f"snapshots{suffix}.png",
                title=f"Snapshots of the chosen plan ({label})",
            )
        )
    if base.segments:
        executed = [s.execution for s in base.segments]
        have = any(e is not None for e in executed)
        written.append(
            plot_forces(
                base.task,
                executed_plan,
                out_dir / f"forces{suffix}.png",
                executed=executed if have else None,
                title=f"Executed segments ({label}"
                + ("; thin: torques applied in PyBullet)" if have else ")"),
            )
        )
        if trajectory:
            path = out_dir / f"trajectory{suffix}.csv"
            write_episode_csv(base, path)
            written.append(path)
    return written


def plot_planned_vs_executed(
    runs: Sequence[tuple[str, Sequence, str]],
    path: str | Path,
    title: str | None = None,
) -> Path:
    """Planned against executed object trajectories, one column per run.

    Rows: the object pose ``x``, ``z`` [mm] and ``phi`` [deg] of every planned segment (dashed:
    the model's plan, which in closed loop starts from the measured state) and of the PyBullet
    execution (solid), and the distance between them [mm] (executed minus planned position),
    against time; switching times are dotted vertical lines.

    Args:
        runs: ``(label, segments, outcome)`` per column: the episode's
            :class:`~wag_gym.envs.whole_arm_grasp.Segment` list (plans with their executions)
            and a line of text on how it ended.
        path: Output PNG.
        title: Figure title.

    Returns:
        The path written.

    Raises:
        ValueError: for no runs or a run without an executed segment.
    """
    if not runs:
        raise ValueError("plot_planned_vs_executed needs at least one run")
    fig, axes = plt.subplots(
        4, len(runs), figsize=(6.5 * len(runs), 10), sharex=True, squeeze=False
    )
    scale = (1e3, 1e3, math.degrees(1.0))
    names = ("x [mm]", "z [mm]", "\u03c6 [deg]")
    for col, (label, segments, outcome) in enumerate(runs):
        executed = [s for s in segments if s.execution is not None and len(s.execution.t)]
        if not executed:
            raise ValueError(f"run {label!r} has no executed segment to draw")
        for n, seg in enumerate(executed):
            plan, ex = seg.plan, seg.execution
            for r in range(3):
                ax = axes[r, col]
                ax.plot(
                    plan.t,
                    scale[r] * plan.q[:, r],
                    ls="--",
                    lw=1.2,
                    color="tab:blue",
                    label="planned" if n == 0 else None,
                )
                ax.plot(
                    ex.t,
                    scale[r] * ex.q[:, r],
                    lw=1.0,
                    color="tab:red",
                    label="executed" if n == 0 else None,
                )
            axes[3, col].plot(ex.t, 1e3 * ex.position_error, lw=1.0, color="tab:red")
            for ax in axes[:, col]:
                ax.axvline(float(plan.t[0]), color="0.5", ls=":", lw=0.8)
        for r in range(3):
            axes[r, col].set_ylabel(names[r])
        axes[3, col].set_ylabel("|executed - planned| [mm]")
        axes[3, col].set_xlabel("t [s]")
        axes[0, col].set_title(f"{label}\n{outcome}", fontsize=9)
        axes[0, col].legend(fontsize=8, loc="best")
        for ax in axes[:, col]:
            ax.grid(lw=0.3)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def plot_versus_targets(
    columns: Sequence[tuple[str, Sequence[dict]]],
    targets: dict,
    path: str | Path,
    title: str | None = None,
) -> Path:
    """Each policy's cost ratio against how many times faster it decides than another policy,
    with the targets' region, one panel per other policy.

    Points are :func:`experiments.benchmark.versus_rows` rows: x the decision-time ratio
    (``speedup``, log scale), y the executed-cost ratio over the episodes both solve; a filled
    marker succeeds on at least ``targets["success"]`` of the task set, a hollow one does not.
    The shaded region is the targets': at least ``times_faster`` times faster and a cost ratio
    of at most ``cost_ratio``. Policies are numbered, the legend names them.

    Args:
        columns: ``(other, points)`` per panel; each point ``{name, speedup, ratio, success}``
            (``success`` the policy's success rate on the task set), with a ratio and a speedup.
        targets: ``{cost_ratio, times_faster, success}``.
        path: Output PNG.
        title: Figure title.

    Returns:
        The path written.

    Raises:
        ValueError: for no panels or a panel with nothing to draw.
    """
    if not columns:
        raise ValueError("plot_versus_targets needs at least one panel")
    fig, axes = plt.subplots(1, len(columns), figsize=(11.5 * len(columns), 6.5), squeeze=False)
    for ax, (other, drawn) in zip(axes[0], columns):
        if not drawn:
            raise ValueError(f"the panel against {other!r} has no point to draw")
        xs = [p["speedup"] for p in drawn] + [targets["times_faster"]]
        ys = [p["ratio"] for p in drawn] + [targets["cost_ratio"]]
        x_hi, y_lo, y_hi = 2.0 * max(xs), min(ys) - 0.02, max(ys) + 0.02
        ax.fill_between([targets["times_faster"], x_hi], y_lo, targets["cost_ratio"],
                        color="tab:green", alpha=0.12, lw=0,
                        label=f"targets: >= {targets['times_faster']:g}x faster, cost ratio "
                              f"<= {targets['cost_ratio']:g}")  # fmt: skip
        ax.axvline(targets["times_faster"], color="tab:green", ls="--", lw=1.0)
        ax.axhline(targets["cost_ratio"], color="tab:green", ls="--", lw=1.0)
        ax.axhline(1.0, color="0.5", ls=":", lw=1.0)
        for n, p in enumerate(drawn, start=1):
            met = p["success"] >= targets["success"]
            ax.scatter(p["speedup"], p["ratio"], s=60, zorder=3, edgecolors="tab:blue",
                       facecolors="tab:blue" if met else "none")  # fmt: skip
            ax.annotate(str(n), (p["speedup"], p["ratio"]), xytext=(5, 4),
                        textcoords="offset points", fontsize=8)  # fmt: skip
            ax.scatter([], [], s=0, label=f"{n}: {p['name']} ({p['success']:.0%})")
        ax.set_xscale("log")
        ax.set_xlim(0.5 * min(xs), x_hi)
        ax.set_ylim(y_lo, y_hi)
        ax.set_xlabel(f"decision time: times below {other}'s")
        ax.set_ylabel(f"executed cost / {other}'s (episodes both solve)")
        ax.set_title(f"against {other}: filled = success >= {targets['success']:.0%}",
                     fontsize=9)  # fmt: skip
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), handlelength=0)
        ax.grid(lw=0.3, which="both")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path)
