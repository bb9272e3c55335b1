"""Reproduction of the paper's section 5 results on the default task.

``python -m experiments.paper [--config experiments/configs/paper.yaml] [--out results/paper]
[--quick]`` writes ``report.md``, ``paper.json``, ``paper_sequence_scan.csv`` and figures into
the output directory:

(i)   the mode types allowed by the counting conditions (eq. 22-23, giving eq. 34-35 for the
      planar 4-joint hand), computed by :func:`wag_gym.mode_types`, the number of concrete mode
      strings of each type, and the concrete modes of the contacts present at ``t = 0``
      checked with (22)-(28) (:func:`wag_gym.check_feasibility`) and with the contact-force
      problem of eq. 32 at rest;
(ii)  the paper's chosen sequence ``R1R2 -> R1R2 -> S1R2 -> R1R2`` (canonical ``-R-R, -R-R,
      -S-R, -R-R``) evaluated with :func:`wag_gym.evaluate_plan` for every ``t1 < t2 < t3`` on a
      grid (default 0.1 s): how many are feasible, the cheapest (eq. 31), the histogram of the
      first failure (segment, condition, link); plus two diagnostics that explain it: the
      window of end times for which ``-S-R`` is feasible as the *first* segment, and the
      failure of ``-S-R`` started after a rolling segment;
(iii) the randomized planner (``it_max = 10``, seeds 0..4): its cheapest sequence per seed, the
      cheapest sequence it found that contains a sliding segment, and the exhaustive grid
      optimum (:func:`baselines.policies.exhaustive_search`) for reference; snapshots (fig. 11)
      and force plots of the cheapest sliding plan, and the transition graph (fig. 10) for the
      paper's ``it_max = 2``.
"""

from __future__ import annotations

import argparse
import collections
import csv
import itertools
import json
import sys
import time
from pathlib import Path

import numpy as np

from baselines.planner import RandomizedPlanner
from baselines.policies import exhaustive_search
from experiments import CONFIG_DIR
from experiments.figures import mode_label, plot_forces, plot_snapshots, plot_transition_graph
from wag_gym.grasp import initial_grasp
from wag_gym.mechanics.feasibility import check_feasibility
from wag_gym.mechanics.instant import counting_condition
from wag_gym.mechanics.inverse import solve_segment
from wag_gym.modes import ContactMode, mode_types, modes_for_contacts, type_label
from wag_gym.plan import evaluate_plan
from wag_gym.task import DEFAULT_TASK, TaskParams
from wag_gym.trajectory import nominal_pose

__all__ = [
    "PAPER_SEQUENCE",
    "MIRRORED_SEQUENCE",
    "mode_type_table",
    "initial_modes",
    "scan_paper_sequence",
    "sliding_diagnostics",
    "planner_comparison",
    "run",
    "main",
]

#: The paper's minimum-cost transition (fig. 10 (a)): R1R2 -> R1R2 -> S1R2 -> R1R2.
PAPER_SEQUENCE = ("R1R2", "R1R2", "S1R2", "R1R2")

#: The same sequence with the fingers numbered the other way (finger 2 slides).
MIRRORED_SEQUENCE = ("R1R2", "R1R2", "R1S2", "R1R2")


def _grid(step: float, t_goal: float) -> list[float]:
    n = int(round(t_goal / step))
    if n < 2 or abs(n * step - t_goal) > 1e-9:
        raise ValueError(f"grid step {step} must divide t_goal={t_goal} into >= 2 slots")
    return [round(k * step, 10) for k in range(1, n)]


def mode_type_table() -> list[dict]:
    """The mode types of eq. 35 and how many concrete four-link modes each has.

    Returns:
        One row per type ``(n_R, n_S)`` of :func:`wag_gym.mode_types` (planar, 4 joints): the
        paper's label, ``2 n_R + n_S`` and the number of mode strings of that type over the four
        links (a type says how many contacts roll and slide, not which links).
    """
    counts: collections.Counter = collections.Counter()
    for chars in itertools.product("-RS", repeat=4):
        m = ContactMode("".join(chars))
        if counting_condition(m.codes) == 0:
            counts[(m.n_rolling, m.n_sliding)] += 1
    return [
        {
            "n_R": nr,
            "n_S": ns,
            "type": type_label(nr, ns),
            "rows": 2 * nr + ns,
            "n_modes": counts[(nr, ns)],
        }
        for nr, ns in mode_types()
    ]


def initial_modes(task: TaskParams, theta: np.ndarray) -> list[dict]:
    """Every mode of the contacts present at ``t = 0``, checked at the initial state.

    Args:
        task: Task parameters.
        theta: Initial joint angles.

    Returns:
        Per mode: canonical and paper name, type, the verdict of (22)-(28) alone (the paper's
        conditions) and with eq. 32 at rest (the environment's mask), and the failed condition.
    """
    rows = []
    for m in modes_for_contacts(task.initial_contacts):
        paper = check_feasibility(task, task.q_start, theta, m)
        full = check_feasibility(task, task.q_start, theta, m, forces=True)
        rows.append(
            {
                "mode": m.text,
                "paper_name": m.paper_name,
                "type": m.type_label,
                "conditions_22_28": paper.feasible,
                "with_forces_eq32": full.feasible,
                "condition": full.condition,
            }
        )
    return rows


def scan_paper_sequence(
    task: TaskParams,
    theta: np.ndarray,
    step: float = 0.1,
    t2_max: float | None = None,
    progress=None,
    sequence=PAPER_SEQUENCE,
) -> dict:
    """Evaluate the paper's sequence for every ``t1 < t2 < t3`` on the grid.

    Args:
        task: Task parameters.
        theta: Initial joint angles.
        step: Grid step [s]; the switching times are the interior grid points.
        t2_max: Only triples with ``t2 <= t2_max`` (the start of the sliding segment), or None.
        progress: Optional callable taking the number of plans just evaluated.
        sequence: The four modes (default :data:`PAPER_SEQUENCE`).

    Returns:
        ``{"step", "n_plans", "n_feasible", "best": {cost, switch_times} | None, "failures":
        [{segment, mode, condition, link, count, first_time_min, first_time_max}], "rows":
        [(t1, t2, t3, feasible, cost, segment, condition, link, time)]}``.
    """
    grid = _grid(step, task.t_goal)
    modes = [str(ContactMode.parse(m)) for m in sequence]
    if len(modes) != 4:
        raise ValueError(f"sequence must have 4 modes (3 switching times), got {list(sequence)}")
    rows, hist, best = [], {}, None
    for times in itertools.combinations(grid, 3):
        if t2_max is not None and times[1] > t2_max + 1e-9:
            continue
        plan = evaluate_plan(task, modes, times, theta0=theta)
        f = plan.failure
        rows.append(
            (
                *times,
                plan.feasible,
                plan.cost if plan.feasible else None,
                None if f is None else f.segment,
                "" if f is None else f.condition,
                None if f is None else f.link,
                None if f is None else f.time,
            )
        )
        if plan.feasible:
            if best is None or plan.cost < best["cost"]:
                best = {"cost": plan.cost, "switch_times": list(times)}
        else:
            key = (f.segment, f.condition, f.link)
            h = hist.setdefault(key, {"count": 0, "t_min": f.time, "t_max": f.time, "lag": []})
            # time into the failing segment (0: at its first instant, the switching time)
            h["count"] += 1
            h["t_min"], h["t_max"] = min(h["t_min"], f.time), max(h["t_max"], f.time)
            h["lag"].append(f.time - ((0.0, *times)[f.segment]))
        if progress is not None:
            progress(1)
    failures = [
        {
            "segment": seg,
            "mode": modes[seg],
            "condition": cond,
            "link": link,
            "count": h["count"],
            "first_time_min": h["t_min"],
            "first_time_max": h["t_max"],
            "max_time_into_segment": float(max(h["lag"])),
            "at_switch": int(sum(1 for v in h["lag"] if abs(v) < 1e-9)),
        }
        for (seg, cond, link), h in sorted(hist.items(), key=lambda kv: -kv[1]["count"])
    ]
    return {
        "step": step,
        "t2_max": t2_max,
        "modes": modes,
        "n_plans": len(rows),
        "n_feasible": sum(1 for r in rows if r[3]),
        "best": best,
        "failures": failures,
        "rows": rows,
    }


def sliding_diagnostics(
    task: TaskParams, theta: np.ndarray, step: float = 0.02, sliding_length: float = 0.3
) -> dict:
    """Where ``-S-R`` (S1R2) can be used on the default task, and why not elsewhere.

    Args:
        task: Task parameters.
        theta: Initial joint angles.
        step: Time step of the first-segment scan [s].
        sliding_length: Length of the ``-S-R`` segment tried after a rolling one [s].

    Returns:
        ``first_segment``: per end time ``t_e`` in ``[3 step, 1]``, whether the segment
        ``[0, t_e]`` of ``-S-R`` is feasible, its cost, its end mode and first failure;
        ``window``: the range of feasible ``t_e``; ``after_rolling``: per switching time ``s``
        on the 0.1 s grid, after the rolling segment ``-R-R`` on ``[0, s]``: the environment's
        start test of ``-S-R`` at ``s`` (:func:`wag_gym.check_feasibility` with eq. 32 at rest),
        the outcome of ``-S-R`` on ``[s, s + sliding_length]`` (its first failure, link and time
        into the segment), and the friction utilisation ``|f_T| / (mu f_N)`` of both second
        links at the end of the rolling segment (1: on the friction pyramid's edge, eq. 4);
        ``utilisation_at_start``: the same at ``t = 0``.
    """
    first = []
    for te in np.arange(3 * step, 1.0 + 1e-9, step):
        te = round(float(te), 10)
        seg = solve_segment(task, "-S-R", 0.0, te, theta)
        f = seg.failure
        first.append(
            {
                "t_end": te,
                "feasible": seg.feasible,
                "cost": seg.cost if seg.feasible else None,
                "end_mode": seg.modes[-1],
                "failure": "" if f is None else f"{f.condition} (link {f.link}) at t={f.time:.3f}",
                "condition": "" if f is None else f.condition,
                "link": None if f is None else f.link,
            }
        )
    ok = [r["t_end"] for r in first if r["feasible"]]

    def utilisation(seg, row: int) -> list[float]:
        fn, ft = seg.f_n[row, [1, 3]], seg.f_t[row, [1, 3]]
        mu = [task.link_friction[k] for k in (1, 3)]
        return [float(abs(t) / (m * n)) if n > 0 else float("nan") for n, t, m in zip(fn, ft, mu)]

    after = []
    for s in _grid(0.1, task.t_goal):
        rolled = solve_segment(task, "-R-R", 0.0, s, theta)
        if not rolled.feasible:
            continue
        th, thd = rolled.theta[-1], rolled.theta_dot[-1]
        q = nominal_pose(task.q_start, task.q_goal, task.t_goal, s)
        start = check_feasibility(task, q, th, "-S-R", theta_dot=thd, forces=True)
        end = min(round(s + sliding_length, 10), task.t_goal)
        seg = solve_segment(task, "-S-R", s, end, th, thd)
        f = seg.failure
        after.append(
            {
                "switch_time": s,
                "start_check": start.condition,
                "segment_end": end,
                "feasible": seg.feasible,
                "failure": "" if f is None else f.condition,
                "link": None if f is None else f.link,
                "time_into_segment": None if f is None else round(f.time - s, 6),
                "utilisation_f1l2_f2l2": utilisation(rolled, -1),
            }
        )
    start_seg = solve_segment(task, "-R-R", 0.0, 0.1, theta)
    return {
        "first_segment": first,
        "window": [min(ok), max(ok)] if ok else None,
        "sliding_length": sliding_length,
        "after_rolling": after,
        "utilisation_at_start": utilisation(start_seg, 0),
    }


def _sliding_goals(graph) -> list:
    """Goal nodes whose path from the root has a sliding segment."""
    out = []
    for n in graph.goal_nodes():
        path = graph.path_to(n.id)[1:]
        if any("S" in p.mode for p in path):
            out.append(n)
    return out


def planner_comparison(
    task: TaskParams, theta: np.ndarray, it_max: int = 10, seeds=range(5)
) -> dict:
    """The randomized planner's cheapest sequences (and cheapest with sliding) per seed.

    Args:
        task: Task parameters.
        theta: Initial joint angles.
        it_max: Generations.
        seeds: Planner seeds.

    Returns:
        ``{"it_max", "runs": [...], "best": run, "best_sliding": {...} | None}``; each run has
        the seed, modes, switch times, cost, evaluations, wall time, graph sizes and the cheapest
        sliding plan of its graph (modes, switch times, cost).
    """
    runs = []
    for seed in seeds:
        r = RandomizedPlanner(task, it_max=it_max, seed=int(seed), theta0=theta).plan()
        slide = None
        goals = _sliding_goals(r.graph)
        if goals:
            g = min(goals, key=lambda n: (n.cost, n.id))
            path = r.graph.path_to(g.id)[1:]
            slide = {
                "modes": [p.mode for p in path],
                "switch_times": [p.t for p in path[:-1]],
                "cost": g.cost,
            }
        runs.append(
            {
                "seed": int(seed),
                "found": r.found,
                "modes": r.modes,
                "switch_times": r.switch_times,
                "cost": r.cost if r.found else None,
                "n_evaluations": r.n_evaluations,
                "wall_time": r.wall_time,
                "n_nodes": r.n_nodes,
                "n_goal_nodes": r.n_goal_nodes,
                "graphs": {k: len(v) for k, v in r.graph.transition_graphs().items()},
                "best_sliding": slide,
            }
        )
    found = [r for r in runs if r["found"]]
    slides = [r["best_sliding"] for r in runs if r["best_sliding"]]
    return {
        "it_max": it_max,
        "runs": runs,
        "best": min(found, key=lambda r: r["cost"]) if found else None,
        "best_sliding": min(slides, key=lambda s: s["cost"]) if slides else None,
    }


def _fmt_times(times) -> str:
    return "(" + ", ".join(f"{t:.3f}" for t in times) + ")"


def _seq(modes) -> str:
    return " -> ".join(f"{mode_label(m, tex=False)} (`{ContactMode.parse(m).text}`)" for m in modes)


def _scan_lines(scan: dict, what: str) -> list[str]:
    lines = [
        "",
        f"Evaluated with `evaluate_plan` for {what} on a {scan['step']} s grid: "
        f"**{scan['n_feasible']} of {scan['n_plans']} plans are feasible**."
        + (
            f" The cheapest costs {scan['best']['cost']:.2f} at switching times "
            f"{_fmt_times(scan['best']['switch_times'])}."
            if scan["best"]
            else ""
        ),
        "",
        "| failing segment | mode | first failure | link | plans | of which at the switch | "
        "failure times [s] | latest time into the segment [s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for f in scan["failures"]:
        lines.append(
            f"| {f['segment'] + 1} | `{f['mode']}` | {f['condition']} | {f['link']} | "
            f"{f['count']} | {f['at_switch']} | {f['first_time_min']:.3f} - "
            f"{f['first_time_max']:.3f} | {f['max_time_into_segment']:.3f} |"
        )
    return lines


def _diagnostic_lines(diag: dict) -> list[str]:
    w = diag["window"]
    first = diag["first_segment"]
    events = [r for r in first if r["feasible"] and r["end_mode"] != "-S-R"]
    lines = [
        "",
        "### Why: where S1R2 (`-S-R`) works",
        "",
        "- As the **first** segment [0, t_e] (scanned every "
        f"{first[1]['t_end'] - first[0]['t_end']:.2f} s up to 1 s) `-S-R` is feasible for t_e in "
        + (f"**[{w[0]:.2f}, {w[1]:.2f}] s**" if w else "**no t_e**")
        + "; the others fail during the segment: "
        + "; ".join(
            f"{c} on link {k} ({n} end times)"
            for (c, k), n in collections.Counter(
                (r["condition"], r["link"]) for r in first if not r["feasible"]
            ).most_common()
        )
        + "."
        + (
            f" A first link touches the object during the segments ending in "
            f"[{events[0]['t_end']:.2f}, {events[-1]['t_end']:.2f}] s (end mode "
            f"`{events[0]['end_mode']}`)."
            if events
            else ""
        ),
        f"- **After** a rolling segment `-R-R` on [0, s], `-S-R` on [s, s + "
        f"{diag['sliding_length']}] (the environment's start test at s, then the segment):",
        "",
        "| s [s] | start test at s (eq. 32 at rest) | segment | link | time into segment [s] | "
        "friction use f1l2, f2l2 at s |",
        "|---|---|---|---|---|---|",
    ]
    for a in diag["after_rolling"]:
        u = a["utilisation_f1l2_f2l2"]
        lag = a["time_into_segment"]
        lines.append(
            f"| {a['switch_time']:.1f} | {a['start_check']} | "
            f"{'feasible' if a['feasible'] else a['failure']} | "
            f"{'' if a['link'] is None else a['link']} | "
            f"{'' if lag is None else format(lag, '.3f')} | "
            f"{u[0]:.3f}, {u[1]:.3f} |"
        )
    u0 = diag["utilisation_at_start"]
    after = diag["after_rolling"]
    ok_after = [a["switch_time"] for a in diag["after_rolling"] if a["feasible"]]
    lines += [
        "",
        "After rolling, the sliding segment is feasible for s in "
        + (", ".join(f"{t:.1f}" for t in ok_after) if ok_after else "none")
        + " s of the grid.",
        "",
        "Friction use is |f_T| / (mu f_N) of the all-rolling plan's minimum-norm contact forces",
        "(eq. 32) at the switching state; 1 is the edge of the friction pyramid (eq. 4).",
        "",
    ]
    at_switch = [a["switch_time"] for a in after if a["time_into_segment"] == 0.0]
    later = [a for a in after if a["time_into_segment"] not in (None, 0.0)]
    links = sorted({a["link"] for a in after if a["link"] is not None})
    u1 = [a["utilisation_f1l2_f2l2"][0] for a in after]
    i_max = int(np.argmax(u1)) if u1 else 0
    lines += [
        "Interpretation (read from these numbers, not a proof): in the all-rolling plan the",
        "minimum-norm forces keep finger 2's contact (link 3) on the edge of its friction pyramid",
        f"({u0[1]:.2f} at t = 0), and finger 1's use grows from {u0[0]:.2f} at t = 0 to "
        + (f"{u1[i_max]:.2f} at s = {after[i_max]['switch_time']:.1f} s" if u1 else "n/a")
        + ": as the object is lifted",
        "and turned, the grasp depends more and more on friction at both contacts. Sliding",
        "finger 1 replaces its tangential force by mu f_N in the direction the slip sets",
        "(eq. 10), and the remaining rolling contact must then balance the object inside its",
        "pyramid. From the initial grasp, where finger 1 has the most margin, that works for",
        "first segments ending in the window above. After a rolling segment "
        + (
            f"(s >= {min(a['switch_time'] for a in after if not a['feasible']):.1f} s) "
            if any(not a["feasible"] for a in after)
            else ""
        )
        + "it fails on link(s) "
        + ", ".join(str(k) for k in links)
        + (
            f", within {max(a['time_into_segment'] for a in later):.2f} s of the switch for "
            f"s <= {max(a['switch_time'] for a in later):.1f} s"
            if later
            else ""
        )
        + (
            f" and at the switching instant itself for s >= {min(at_switch):.1f} s "
            "(the environment's start test already rejects it)."
            if at_switch
            else "."
        ),
    ]
    return lines


def _report(res: dict) -> str:
    types = res["mode_types"]
    init = res["initial_modes"]
    scan = res["scan"]
    diag = res["diagnostics"]
    comp = res["planner"]
    ex = res["exhaustive"]
    lines = [
        "# Paper reproduction: section 5 on the default task",
        "",
        f"Generated by `python -m experiments.paper` in {res['run_time']:.1f} s.",
        "",
        "## Conventions the comparison depends on",
        "",
        "- **Finger numbering**: finger 1 is the one at x = -0.10 m (half the palm to the left of",
        "  the palm midpoint), finger 2 at x = +0.10 m. Links 0..3 of the canonical mode string",
        "  are (finger 1 link 1, finger 1 link 2, finger 2 link 1, finger 2 link 2).",
        "- **The paper's subscripts are finger numbers** and its modes name the second links only:",
        "  R1R2 = `-R-R`, S1R2 = `-S-R` (finger 1 slides), R1S2 = `-R-S`.",
        "- **Angles** are counter-clockwise in the x-z plane, from +x toward +z; the object starts",
        "  at phi = 20 deg and ends at 0 deg.",
        "- **Gravity** is +z, away from the palm (the palm is on top, the fingers reach down",
        "  around the object, which is lifted toward the palm from z = 0.30 m to 0.15 m).",
        "  The paper's figure 9 is not available to confirm these readings. If the paper numbers",
        "  the fingers the other way (finger 1 at x = +0.10 m), its S1R2 is our `-R-S`; that",
        "  variant is scanned too (below). If its gravity pointed toward the palm, the task",
        "  would be a different physical problem and the comparison would not carry over.",
        "",
        "## (i) Feasible mode types (eq. 34-35)",
        "",
        "Derived by `wag_gym.mode_types()` from n_R + n_S <= 4 and 3 <= 2 n_R + n_S <= 4:",
        "",
        "| type | n_R | n_S | 2 n_R + n_S | concrete mode strings |",
        "|---|---|---|---|---|",
    ]
    for t in types:
        lines.append(f"| {t['type']} | {t['n_R']} | {t['n_S']} | {t['rows']} | {t['n_modes']} |")
    paper_set = {"RR", "RS", "2SR", "3S", "4S"}
    got = {t["type"] for t in types}
    lines += [
        "",
        f"The set is {{{', '.join(t['type'] for t in types)}}}: "
        + ("**the paper's eq. 35 exactly**." if got == paper_set else "**differs from eq. 35**."),
        "",
        "Modes of the contacts present at t = 0 (second links), at the initial grasp:",
        "",
        "| mode | paper | type | (22)-(28) | with eq. 32 at rest | first failed condition |",
        "|---|---|---|---|---|---|",
    ]
    for r in init:
        lines.append(
            f"| `{r['mode']}` | {r['paper_name'] or ''} | {r['type']} | "
            f"{'yes' if r['conditions_22_28'] else 'no'} | "
            f"{'yes' if r['with_forces_eq32'] else 'no'} | {r['condition']} |"
        )
    ok0 = [r["paper_name"] or r["mode"] for r in init if r["with_forces_eq32"]]
    lines += [
        "",
        f"Feasible at t = 0 with the force problem: {', '.join(ok0)}. The paper's fig. 10 shows",
        "three graphs (first modes R1R2, R1S2, S1R2); here R1S2 fails the friction pyramid at",
        "rest at t = 0, so the planner can only grow the R1R2 and S1R2 graphs.",
        "",
        "## (ii) The paper's sequence R1R2 -> R1R2 -> S1R2 -> R1R2",
        "",
    ]
    lines += _scan_lines(scan, "every t1 < t2 < t3")
    lines += _scan_lines(res["scan_fine"], f"t2 <= {res['scan_fine']['t2_max']} s (near the start)")
    mir = res["scan_mirrored"]
    lines += [
        "",
        "With the other finger numbering (`"
        + ", ".join(mir["modes"])
        + "`, i.e. finger 2 slides):",
    ]
    lines += _scan_lines(mir, "every t1 < t2 < t3")
    lines += _diagnostic_lines(diag)
    feasible_any = scan["n_feasible"] + res["scan_fine"]["n_feasible"] > 0
    lines += [
        "",
        (
            "**So the paper's sequence is infeasible here** at every switching-time triple "
            "scanned, and in particular it is not the cheapest."
            if not feasible_any
            else "**The paper's sequence is feasible for some switching times** (above); "
            "compare its cheapest cost with the planner's below."
        ),
        "",
        f"## (iii) What the planner finds (it_max = {comp['it_max']}, seeds "
        f"{', '.join(str(r['seed']) for r in comp['runs'])})",
        "",
        "| seed | cheapest sequence | switching times [s] | cost (eq. 31) | evaluations | "
        "wall [s] | subgoals per graph | cheapest with sliding |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in comp["runs"]:
        s = r["best_sliding"]
        lines.append(
            f"| {r['seed']} | {' -> '.join(mode_label(m, tex=False) for m in r['modes'])} | "
            f"{_fmt_times(r['switch_times'])} | "
            + (f"{r['cost']:.2f}" if r["found"] else "none")
            + f" | {r['n_evaluations']} | {r['wall_time']:.2f} | "
            + ", ".join(f"{mode_label(k, tex=False)}: {v}" for k, v in r["graphs"].items())
            + " | "
            + (
                f"{' -> '.join(mode_label(m, tex=False) for m in s['modes'])} {s['cost']:.2f}"
                if s
                else "none"
            )
            + " |"
        )
    best = comp["best"]
    bs = comp["best_sliding"]
    lines += [""]
    if best:
        lines.append(
            f"Cheapest over the seeds: {_seq(best['modes'])} at {_fmt_times(best['switch_times'])},"
            f" cost **{best['cost']:.2f}**."
        )
    if bs:
        lines.append(
            f"Cheapest with a sliding segment: {_seq(bs['modes'])} at "
            f"{_fmt_times(bs['switch_times'])}, cost {bs['cost']:.2f}"
            + (
                f" ({100 * (bs['cost'] / best['cost'] - 1):+.1f} % vs the cheapest)."
                if best
                else "."
            )
        )
    if ex["found"]:
        lines.append(
            f"Exhaustive search on the {ex['grid']} s grid (exact on that grid, "
            f"{ex['n_evaluations']} evaluations, {ex['wall_time']:.1f} s): "
            f"{_seq(ex['modes'])} at {_fmt_times(ex['switch_times'])}, cost "
            f"**{ex['cost']:.2f}**."
        )
    rolling_only = [
        plan["modes"]
        for plan in ([best] if best else []) + ([ex] if ex["found"] else [])
        if all(m == "-R-R" for m in plan["modes"])
    ]
    feasible_any = scan["n_feasible"] + res["scan_fine"]["n_feasible"] > 0
    lines += ["", "### Verdict", ""]
    if best and ex["found"] and len(rolling_only) == 2:
        lines += [
            "The cheapest plans found (planner and exhaustive grid search) keep both contacts",
            "rolling (R1R2 throughout) and only re-time the rest-to-rest segments: "
            f"{ex['cost']:.2f} on the {ex['grid']} s grid and {best['cost']:.2f} by the planner,",
            f"against {res['single_rolling_cost']:.2f} for the single 2 s rolling segment.",
        ]
    if bs and best:
        lines.append(
            f"Every sliding plan the planner found costs more; the cheapest costs {bs['cost']:.2f}."
        )
    mir = res["scan_mirrored"]
    if mir["n_feasible"] and best:
        b = mir["best"]
        lines += [
            "",
            "With the other finger numbering (finger 2 slides, `" + ", ".join(mir["modes"]) + "`)"
            f" the sequence is feasible for {mir['n_feasible']} of {mir['n_plans']} switching-time"
            f" triples; the cheapest costs {b['cost']:.2f} at {_fmt_times(b['switch_times'])}, "
            f"{100 * (b['cost'] / best['cost'] - 1):+.1f} % against the planner's cheapest. So the"
            " paper's mode sequence exists here only if its finger 1 is our finger 2 (x = +0.10 m),"
            " and even then it is not the cheapest plan.",
        ]
    lines += [
        "",
        (
            "The paper reports R1R2 -> R1R2 -> S1R2 -> R1R2 as the cheapest transition; **we do "
            "not reproduce it**: with the conventions above, mu = 0.2 and the rest-to-rest "
            "segments of eq. 29-30, that sequence violates the friction pyramid (eq. 4) on "
            "finger 2's rolling contact at every switching-time triple scanned (with our finger "
            "numbering)."
            if not feasible_any
            else "The paper's sequence is feasible for some switching times here; see the "
            "costs above for whether it is the cheapest."
        ),
        "",
        "Figures: `transition_graph_it2.png` (fig. 10 analogue, it_max = 2), "
        "`snapshots_sliding.png` and `forces_sliding.png` (fig. 11 analogue for the cheapest "
        "plan with a sliding segment: the sliding link is drawn thin).",
        "",
    ]
    return "\n".join(lines)


def run(
    out: str | Path = "results/paper",
    step: float = 0.1,
    it_max: int = 10,
    seeds=range(5),
    graph_it_max: int = 2,
    graph_seed: int = 3,
    exhaustive_grid: float = 0.25,
    progress=None,
) -> dict:
    """Compute everything and write the report, JSON, scan CSV and figures into ``out``.

    ``paper_sequence_scan.csv`` holds every plan of the main scan (ii); ``paper.json`` the rest
    (summaries of the three scans without their rows).

    Args:
        out: Output directory.
        step: Grid step of the paper-sequence scan [s].
        it_max: Planner generations of the comparison.
        seeds: Planner seeds of the comparison.
        graph_it_max: ``it_max`` of the transition-graph figure (the paper's 2).
        graph_seed: Seed of the transition-graph figure.
        exhaustive_grid: Grid of the exhaustive reference [s].
        progress: Optional callable taking a number of work units done (the scan's plans).

    Returns:
        The results (as written to ``paper.json``, without the scan rows).
    """
    start = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    task = DEFAULT_TASK
    theta = initial_grasp(task).theta
    res: dict = {
        "mode_types": mode_type_table(),
        "initial_modes": initial_modes(task, theta),
    }
    res["scan"] = scan_paper_sequence(task, theta, step, progress=progress)
    res["scan_fine"] = scan_paper_sequence(
        task, theta, step / 2, t2_max=4 * step, progress=progress
    )
    res["scan_mirrored"] = scan_paper_sequence(
        task, theta, step, progress=progress, sequence=MIRRORED_SEQUENCE
    )
    res["diagnostics"] = sliding_diagnostics(task, theta)
    res["planner"] = planner_comparison(task, theta, it_max, seeds)
    res["exhaustive"] = exhaustive_search(task, theta, grid=exhaustive_grid).summary()
    res["single_rolling_cost"] = evaluate_plan(task, ["-R-R"], [], theta0=theta).cost
    graph = RandomizedPlanner(task, it_max=graph_it_max, seed=graph_seed, theta0=theta).plan()
    plot_transition_graph(
        graph.graph,
        out / "transition_graph_it2.png",
        f"Default task, randomized planner it_max = {graph_it_max}, seed {graph_seed}",
    )
    bs = res["planner"]["best_sliding"]
    if bs:
        plan = evaluate_plan(task, bs["modes"], bs["switch_times"], theta0=theta)
        title = "Cheapest plan with a sliding segment (planner)"
        plot_snapshots(task, plan, out / "snapshots_sliding.png", title=title)
        plot_forces(task, plan, out / "forces_sliding.png", title=title)
    with (out / "paper_sequence_scan.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t1", "t2", "t3", "feasible", "cost", "failure_segment", "failure", "link",
                    "failure_time"])  # fmt: skip
        w.writerows(res["scan"]["rows"])
    res["run_time"] = time.perf_counter() - start
    (out / "report.md").write_text(_report(res))
    summary = dict(res)
    for key in ("scan", "scan_fine", "scan_mirrored"):  # the rows of the main scan go to CSV
        summary[key] = {k: v for k, v in res[key].items() if k != "rows"}
    (out / "paper.json").write_text(json.dumps(summary, indent=2, default=float) + "\n")
    return summary


#: The reproduction's settings (the arguments of :func:`run`).
PAPER_CONFIG = CONFIG_DIR / "paper.yaml"
_RUN_KEYS = ("step", "it_max", "seeds", "graph_it_max", "graph_seed", "exhaustive_grid")


def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status."""
    from wag_gym.evaluation.config import UsageError, load_config

    parser = argparse.ArgumentParser(
        prog="python -m experiments.paper", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--config", default=str(PAPER_CONFIG), help="settings (YAML)")
    parser.add_argument("--out", default="results/paper", help="output directory")
    parser.add_argument("--quick", action="store_true", help="the config's tiny 'quick' overlay")
    args = parser.parse_args(argv)
    try:
        cfg = load_config(args.config, _RUN_KEYS, args.quick)
        res = run(args.out, **{k: cfg[k] for k in _RUN_KEYS if k in cfg})
    except (UsageError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.out}/report.md ({res['run_time']:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
