"""The reachable set of the wide task family: which fraction of its draws each capability solves.

``python -m experiments.reachable_set [--config experiments/configs/reachable_set.yaml]
[--out results/reachable_set] [--quick] [--seeds A:B] [--ray [--workers N] | --ray-address
ADDR]`` draws ``n_draws`` tasks of the wide family
(:func:`wag_gym.envs.task_family.seeded_wide_task`, seeds ``seed0 .. seed0 + n_draws - 1``: not
filtered by what any plan reaches, only by an admissible initial grasp) and runs every capability
of the registry :data:`CAPABILITIES` on each. A capability is one function of a draw that says
whether some plan of its kind reaches the goal:

(i)   ``rolling_1``: all-rolling in one segment ``[0, t_goal]`` from the derived initial grasp
      (:func:`wag_gym.grasp.initial_grasp`);
(ii)  ``rolling_grasps``: rolling-only mode sequences with free switching times on a grid
      (:func:`baselines.policies.exhaustive_search` with a rolling-only mode filter) from the
      derived grasp and from up to ``grasps`` further admissible grasps
      (:func:`wag_gym.grasp.admissible_grasps`);
(iii) ``modes``: every mode sequence on a grid with today's event rule
      (:func:`~baselines.policies.exhaustive_search`) from the derived grasp; ``modes_grasps``
      (iii+) the same from the first ``modes_grasps`` grasps of (ii), the derived one first;
(iv)  ``event_decisions``: (iii+) or, failing it, :func:`baselines.search.decision_search` on
      the environment with ``event_rule="decide"`` (a touch ends the segment and every mode of
      the new contact set is tried) from the same grasps, ``decision_max_evaluations`` each;
(v)   ``redundancy``: (iv) or the same search with ``redundancy=True`` as well (``null_levels``
      of the null-space parameter for RS and 3S modes);
(vi)  ``switch_on_move``: (v) or the same search with ``switch_on_move=True`` as well;
(vii) ``regrasp``: (vi) or the same search with ``release=True`` as well (a link may leave the
      object when the rest still holds it, and touch down again later: docs/modeling.md §4).
      Its record also counts, over the decision states the search visits with three or more
      contacts, the verdict on each release that passes the counting conditions (22)-(23)
      (``release_census``: why releases fail, the evidence of this lever's limit).

Each of (iv)-(vii) adds one decision to the previous lever, so it solves what the previous one
solves (such a draw is not searched again: its plan reads ``as <lever>``) and searches the rest.
A record written before a lever existed is completed with the missing levers only (same config).

Every segment is judged as the environment judges it (the pre-check of (22)-(28) and eq. 32 at
rest at its start, the inverse problem, the torque limit). The searches stop at the first plan
that reaches the goal (reachability, not the optimum). For a capability that fails, the **best
attempt** is the one that got furthest in time: its failing condition (a
:class:`wag_gym.failures.FailureCode`), link and time are recorded, and their histogram over the
unsolved draws is the evidence of which physical limit stops each capability.

Outputs in ``--out``: ``records.jsonl`` (one record per draw, written as it finishes; a rerun with
the same config resumes from it), ``records.csv``, ``summary.json``, ``table.md`` and
``goal_poses.png`` (goal x against goal angle, coloured by the least capability that solves the
draw, unsolved in grey). Their headers name the machine, the commit, the config and its SHA-256,
the seeds and the wall time.
"""

from __future__ import annotations

import collections
import csv
import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from experiments import CONFIG_DIR, study_main

__all__ = [
    "BestAttempt",
    "Capability",
    "LeverResult",
    "CAPABILITIES",
    "diverse_grasps",
    "least_capability",
    "evaluate_draw",
    "run",
    "main",
]

#: The study's config (the arguments of :func:`run`).
REACHABLE_CONFIG = CONFIG_DIR / "reachable_set.yaml"

_KEYS = {
    "n_draws": int,
    "seed0": int,
    "torque_limit": float,
    "min_segment": float,
    "max_segments": int,
    "rolling_grid": float,
    "grasps": int,
    "grasp_delta": float,
    "rolling_max_evaluations": int,
    "modes_grid": float,
    "modes_max_evaluations": int,
    "modes_grasps": int,
    "modes_grasps_max_evaluations": int,
    "decision_max_evaluations": int,
}

#: Every key of the study's config: the numbers above and the list ``null_levels``.
CONFIG_KEYS = (*_KEYS, "null_levels")


@dataclass
class LeverResult:
    """What one capability achieved on one draw.

    Attributes:
        solved: Whether some plan of the capability reaches the goal.
        failure: The best attempt's failing condition when unsolved: ``code`` (FailureCode
            value), ``name``, ``link`` (None when no link is concerned) and ``time`` [s].
        n_evaluations: Inverse-problem evaluations spent.
        wall_time: Wall time [s].
        plan: The plan found (modes, switch times, grasp index), or None.
        complete: False when an evaluation budget stopped a search before it was exhausted.
    """

    solved: bool
    failure: dict | None
    n_evaluations: int
    wall_time: float
    plan: dict | None = None
    complete: bool = True
    census: dict | None = None


@dataclass(frozen=True)
class Capability:
    """One column of the table: a key, its label and the function that runs it (None: not yet
    implemented). The function takes ``(ctx, cfg)`` and returns a :class:`LeverResult`."""

    key: str
    label: str
    run: Callable[[dict, dict], LeverResult] | None


class BestAttempt:
    """An ``exhaustive_search`` observer keeping the failure that came latest in time."""

    def __init__(self, torque_limit: float, t_goal: float) -> None:
        self.torque_limit = torque_limit
        self.t_goal = t_goal
        self.best: dict | None = None

    def _offer(self, code: int, link, t: float, t0: float, t1: float, mode: str) -> None:
        from wag_gym.failures import FailureCode

        # progress along the nominal path: the segment's quintic time scaling (eq. 29-30)
        u = 0.0 if t1 <= t0 else min(max((t - t0) / (t1 - t0), 0.0), 1.0)
        progress = (t0 + (t1 - t0) * u**3 * (10.0 - 15.0 * u + 6.0 * u * u)) / self.t_goal
        if self.best is None or progress > self.best["progress"] + 1e-9:
            self.best = {
                "code": int(code),
                "name": FailureCode(int(code)).name,
                "link": None if link is None else int(link),
                "time": round(float(t), 4),
                "progress": round(float(progress), 4),
                "mode": mode,
            }

    def from_info(self, mode, t_start, t_end, info) -> None:
        """The observer of :func:`baselines.search.decision_search` (a failed decision)."""
        link = None if info["failure_link"] < 0 else info["failure_link"]
        self._offer(info["failure_code"], link, info["failure_time"], t_start, t_end, mode)

    def __call__(self, mode, t_start, t_end, seg, report) -> None:
        from wag_gym.failures import FailureCode

        if seg is None:
            self._offer(report.code, None, t_start, t_start, t_start, mode)
        elif seg.failure is not None:
            f = seg.failure
            self._offer(int(f.code), f.link, f.time, t_start, t_end, mode)
        elif len(seg.tau) and float(np.abs(seg.tau).max()) > self.torque_limit:
            i = int(np.argmax(np.abs(seg.tau).max(axis=1) > self.torque_limit))
            self._offer(FailureCode.TORQUE_LIMIT, None, float(seg.t[i]), t_start, t_end, mode)


def _search(task, theta, cfg: dict, grid: float, rolling: bool, budget: int, max_segments=None):
    from baselines.policies import exhaustive_search

    observer = BestAttempt(cfg["torque_limit"], task.t_goal)
    res = exhaustive_search(
        task,
        theta,
        grid=grid,
        min_segment=min(cfg["min_segment"], grid),
        max_segments=max_segments or cfg["max_segments"],
        torque_limit=cfg["torque_limit"],
        forces=True,
        max_evaluations=budget,
        mode_filter=(lambda m: m.n_sliding == 0) if rolling else None,
        first_found=True,
        observer=observer,
    )
    return res, observer.best


def _combine(results: list[tuple], wall: float) -> LeverResult:
    """One lever over several searches (one per grasp): solved when any is; else the furthest."""
    n_eval = sum(r.n_evaluations for r, _, _ in results)
    complete = all(r.complete for r, _, _ in results)
    for r, _, g in results:
        if r.found:
            times = [round(float(t), 6) for t in r.switch_times]
            plan = {"grasp": g, "modes": r.modes, "switch_times": times}
            return LeverResult(True, None, n_eval, wall, plan, complete)
    fails = [(f, g) for _, f, g in results if f is not None]
    best = None
    for f, g in fails:
        if best is None or f["progress"] > best["progress"] + 1e-9:
            best = {**f, "grasp": g}
    return LeverResult(False, best, n_eval, wall, None, complete)


def _rolling_1(ctx: dict, cfg: dict) -> LeverResult:
    start = time.perf_counter()
    task = ctx["task"]
    res, fail = _search(
        task, ctx["grasps"][0].theta, cfg, task.t_goal, True, cfg["rolling_max_evaluations"], 1
    )
    return _combine([(res, fail, 0)], time.perf_counter() - start)


def _rolling_grasps(ctx: dict, cfg: dict) -> LeverResult:
    start = time.perf_counter()
    task = ctx["task"]
    out = []
    for g, cand in enumerate(ctx["grasps"]):
        res, fail = _search(
            task, cand.theta, cfg, cfg["rolling_grid"], True, cfg["rolling_max_evaluations"]
        )
        out.append((res, fail, g))
        if res.found:
            break
    return _combine(out, time.perf_counter() - start)


def _modes_from(ctx: dict, cfg: dict, n_grasps: int, budget: int) -> LeverResult:
    start = time.perf_counter()
    task = ctx["task"]
    out = []
    for g, cand in enumerate(ctx["grasps"][:n_grasps]):
        res, fail = _search(task, cand.theta, cfg, cfg["modes_grid"], False, budget)
        out.append((res, fail, g))
        if res.found:
            break
    return _combine(out, time.perf_counter() - start)


def _modes(ctx: dict, cfg: dict) -> LeverResult:
    return _modes_from(ctx, cfg, 1, cfg["modes_max_evaluations"])


def _modes_grasps(ctx: dict, cfg: dict) -> LeverResult:
    return _modes_from(ctx, cfg, cfg["modes_grasps"], cfg["modes_grasps_max_evaluations"])


#: The environment arguments of the levers (iv)-(vi), each adding one decision to the previous.
_DECISION_LEVERS = {
    "event_decisions": {"event_rule": "decide"},
    "redundancy": {"event_rule": "decide", "redundancy": True},
    "switch_on_move": {"event_rule": "decide", "redundancy": True, "switch_on_move": True},
    "regrasp": {
        "event_rule": "decide", "redundancy": True, "switch_on_move": True, "release": True,
    },
}  # fmt: skip


class _ReleaseCensus:
    """Counts the verdicts on releases at the decision states a search visits (``on_state``):
    for each state with three or more contacts, each release mode that passes (22)-(23) is
    checked with ``mode_refusal``; ``counts`` maps a verdict (a FailureCode name, or
    ``ADMITTED``) to its number."""

    def __init__(self) -> None:
        self.counts: collections.Counter = collections.Counter()
        self.states = 0

    def __call__(self, env) -> None:
        from wag_gym.envs.whole_arm_grasp import candidate_modes
        from wag_gym.modes import N_RELEASE_MODES, decode_mode, released_link

        if len(env.contacts) < 3:
            return
        self.states += 1
        _, counted, _ = candidate_modes(env.contacts, N_RELEASE_MODES)
        for i in counted:
            if released_link(int(i)) is None:
                continue
            _, code = env.mode_refusal(decode_mode(int(i), env.contacts))
            self.counts["ADMITTED" if code == 0 else code.name] += 1


def _decisions(key: str) -> Callable[[dict, dict], LeverResult]:
    """Lever ``key`` of :data:`_DECISION_LEVERS`: the union of the previous capability and
    :func:`baselines.search.decision_search` on the env with the lever's arguments, from the
    first ``modes_grasps`` grasps of (ii) (``decision_max_evaluations`` per grasp). A draw the
    previous capability solved is solved (its plan is one of this lever's plans) and not
    searched again."""

    def run(ctx: dict, cfg: dict) -> LeverResult:
        from baselines.search import decision_search
        from wag_gym.envs.whole_arm_grasp import WholeArmGraspEnv

        start = time.perf_counter()
        prev = ctx["results"][_previous(key)]
        if prev.solved:
            return LeverResult(True, None, 0, 0.0, {"inherited": _previous(key)}, True)
        task = ctx["task"]
        env = WholeArmGraspEnv(
            physics="model",
            torque_limit=cfg["torque_limit"],
            min_segment=cfg["min_segment"],
            max_decisions=cfg["max_segments"],
            **_DECISION_LEVERS[key],
        )
        out = []
        census = _ReleaseCensus() if env.release else None
        for g, cand in enumerate(ctx["grasps"][: cfg["modes_grasps"]]):
            env.reset(options={"task": task, "grasp": cand})
            observer = BestAttempt(cfg["torque_limit"], task.t_goal)
            res = decision_search(
                env,
                grid=cfg["modes_grid"],
                null_levels=cfg["null_levels"],
                max_evaluations=cfg["decision_max_evaluations"],
                first_found=True,
                observer=observer.from_info,
                on_state=census,
            )
            out.append((res, observer.best, g))
            if res.found:
                break
        lever = _combine(out, time.perf_counter() - start)
        if lever.plan is not None:
            res = out[-1][0]
            lever.plan.update(null_motions=res.null_motions, touches=res.touches)
        if census is not None:
            lever.census = {"states": census.states, **dict(census.counts)}
        return lever

    return run


def _previous(key: str) -> str:
    keys = [c.key for c in CAPABILITIES]
    return keys[keys.index(key) - 1]


#: The capabilities in table order; a lever is one function added here.
CAPABILITIES: tuple[Capability, ...] = (
    Capability("rolling_1", "(i) all-rolling, one segment, derived grasp", _rolling_1),
    Capability(
        "rolling_grasps",
        "(ii) all-rolling, free switching times, best admissible grasp",
        _rolling_grasps,
    ),  # fmt: skip
    Capability("modes", "(iii) mode sequences, today's event rule, derived grasp", _modes),
    Capability(
        "modes_grasps",
        "(iii+) mode sequences, today's event rule, the (ii) grasps",
        _modes_grasps,
    ),  # fmt: skip
    Capability(
        "event_decisions", "(iv) + event decisions", _decisions("event_decisions")
    ),  # fmt: skip
    Capability("redundancy", "(v) + redundancy", _decisions("redundancy")),
    Capability("switch_on_move", "(vi) + switching on the move", _decisions("switch_on_move")),
    Capability("regrasp", "(vii) + release and re-grasp", _decisions("regrasp")),
)


def diverse_grasps(derived_theta, candidates, k: int, delta: float) -> list:
    """The derived grasp and up to ``k`` further admissible grasps, spread over joint space.

    Greedy in the candidates' order (least static torque first): a candidate is kept when its
    joint angles differ from every kept one by more than ``delta`` [rad] in some joint (max
    norm). Candidates within ``delta`` of a kept one are represented by it.

    Returns:
        A list of objects with ``theta``: the derived grasp first.
    """
    derived_theta = np.asarray(derived_theta, dtype=float)
    first = next(
        (c for c in candidates if np.array_equal(c.theta, derived_theta)),
        None,
    )
    kept = [first] if first is not None else [_Theta(derived_theta)]
    for c in candidates:
        if len(kept) > k:
            break
        if all(np.max(np.abs(c.theta - q.theta)) > delta for q in kept):
            kept.append(c)
    return kept


@dataclass(frozen=True)
class _Theta:
    theta: np.ndarray


def _task_fields(draw) -> dict:
    t = draw.task
    a, b = t.semi_axes
    phi = t.q_goal[2]
    lowest = math.sqrt((a * math.sin(phi)) ** 2 + (b * math.cos(phi)) ** 2)
    return {
        "x_start": t.q_start[0],
        "z_start": t.q_start[1],
        "phi_start_deg": math.degrees(t.q_start[2]),
        "x_goal": t.q_goal[0],
        "z_goal": t.q_goal[1],
        "phi_goal_deg": math.degrees(phi),
        "z_goal_clearance": t.q_goal[1] - lowest,
        "a": a,
        "b": b,
        "object_mass": t.object_mass,
        "mu": t.mu,
        "link_radius": t.link_radius,
    }


def evaluate_draw(seed: int, cfg: dict, previous: dict | None = None) -> dict:
    """Draw task ``seed`` of the wide family and run every implemented capability on it.

    ``previous``: a record of the same draw and config written before some capability existed;
    its levers are kept and only the missing ones run (its wall time is added)."""
    from wag_gym.envs.task_family import seeded_wide_task
    from wag_gym.grasp import admissible_grasps

    start = time.perf_counter()
    draw = seeded_wide_task(seed)
    cands = admissible_grasps(draw.task)
    grasps = diverse_grasps(draw.grasp.theta, cands, cfg["grasps"], cfg["grasp_delta"])
    t_draw = time.perf_counter() - start
    ctx = {"task": draw.task, "draw": draw, "grasps": grasps}
    rec = {
        "seed": int(seed),
        **_task_fields(draw),
        "n_discarded": len(draw.discarded),
        "discarded": list(draw.discarded),
        "n_admissible_grasps": len(cands),
        "n_grasps_tried": len(grasps),
        "derived_rolling_reach": draw.grasp.rolling_reach,
        "draw_time": t_draw,
        "levers": {},
    }
    ctx["results"] = {}
    kept = previous["levers"] if previous is not None else {}
    for cap in CAPABILITIES:
        if cap.run is None:
            continue
        if cap.key in kept:
            rec["levers"][cap.key] = kept[cap.key]
            ctx["results"][cap.key] = LeverResult(**kept[cap.key])
            continue
        r = cap.run(ctx, cfg)
        ctx["results"][cap.key] = r
        rec["levers"][cap.key] = {
            "solved": r.solved,
            "failure": r.failure,
            "n_evaluations": r.n_evaluations,
            "wall_time": r.wall_time,
            "plan": r.plan,
            "complete": r.complete,
        }
        if r.census is not None:
            rec["levers"][cap.key]["census"] = r.census
    rec["wall_time"] = (
        time.perf_counter() - start + (previous["wall_time"] if previous is not None else 0.0)
    )
    return rec


def read_records(path: str | Path) -> list[dict]:
    """The study's records in ``path`` (``records.jsonl``), one per draw in seed order: the last
    line of a seed wins (a record completed with a new lever is appended after the old one)."""
    by_seed: dict[int, dict] = {}
    for line in Path(path).read_text().splitlines():
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            continue  # a record cut by an interrupted run
        by_seed[rec["seed"]] = rec
    return [by_seed[s] for s in sorted(by_seed)]


def _complete(rec: dict) -> bool:
    """Whether a record has every implemented capability."""
    return all(c.key in rec["levers"] for c in CAPABILITIES if c.run is not None)


def _check_config(cfg: dict) -> dict:
    from wag_gym.evaluation.config import UsageError

    out = {}
    for key, kind in _KEYS.items():
        if key not in cfg:
            raise UsageError(f"config {cfg['path']!r}: missing key {key!r}")
        v = cfg[key]
        ok = (
            isinstance(v, int) and not isinstance(v, bool)
            if kind is int
            else isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        )
        zero_ok = key in ("seed0", "grasps")
        if not ok or v < 0 or (not zero_ok and v == 0):
            sign = "non-negative" if zero_ok else "positive"
            what = "integer" if kind is int else "number"
            raise UsageError(f"config {cfg['path']!r}: {key} must be a {sign} {what}, got {v!r}")
        out[key] = kind(v)
    levels = cfg.get("null_levels")
    if not (
        isinstance(levels, list)
        and levels
        and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and -1.0 <= v <= 1.0
            for v in levels
        )
    ):
        raise UsageError(
            f"config {cfg['path']!r}: null_levels must be a non-empty list of numbers in "
            f"[-1, 1], got {levels!r}"
        )
    out["null_levels"] = [float(v) for v in levels]
    return out


def least_capability(rec: dict) -> str | None:
    """The first capability of :data:`CAPABILITIES` that solves a draw's record (None: none)."""
    for cap in CAPABILITIES:
        lev = rec["levers"].get(cap.key)
        if lev is not None and lev["solved"]:
            return cap.key
    return None


def _histograms(records: list[dict]) -> dict:
    """Per implemented capability: counts of (failure name, link) over its unsolved draws."""
    out = {}
    for cap in CAPABILITIES:
        if cap.run is None:
            continue
        c = collections.Counter()
        times = collections.defaultdict(list)
        for rec in records:
            lev = rec["levers"][cap.key]
            if lev["solved"]:
                continue
            f = lev["failure"]
            key = "none recorded" if f is None else f"{f['name']} (link {f['link']})"
            c[key] += 1
            if f is not None:
                times[key].append((f["time"], f["progress"]))
        out[cap.key] = [
            {
                "failure": k,
                "count": n,
                "time_median": float(np.median([t for t, _ in times[k]])) if times[k] else None,
                "progress_median": (
                    float(np.median([p for _, p in times[k]])) if times[k] else None
                ),
            }
            for k, n in c.most_common()
        ]
    return out


def _summary(records: list[dict], cfg: dict, header: dict) -> dict:
    n = len(records)
    rows = []
    for cap in CAPABILITIES:
        if cap.run is None:
            rows.append({"key": cap.key, "label": cap.label, "implemented": False})
            continue
        levs = [r["levers"][cap.key] for r in records]
        solved = sum(lev["solved"] for lev in levs)
        rows.append(
            {
                "key": cap.key,
                "label": cap.label,
                "implemented": True,
                "solved": solved,
                "fraction": solved / n if n else None,
                "incomplete_searches": sum(not lev["complete"] for lev in levs),
                "wall_time_mean": float(np.mean([lev["wall_time"] for lev in levs])),
                "evaluations_mean": float(np.mean([lev["n_evaluations"] for lev in levs])),
            }
        )
    least = collections.Counter(least_capability(r) or "unsolved" for r in records)
    monotone = {
        "rolling_1 within rolling_grasps": all(
            r["levers"]["rolling_grasps"]["solved"] for r in records
            if r["levers"]["rolling_1"]["solved"]
        ),
        "rolling_1 within modes": all(
            r["levers"]["modes"]["solved"] for r in records if r["levers"]["rolling_1"]["solved"]
        ),
    }  # fmt: skip
    census: collections.Counter = collections.Counter()
    for r in records:
        census.update(r["levers"].get("regrasp", {}).get("census") or {})
    discarded = collections.Counter()
    for r in records:
        for d in r["discarded"]:
            discarded[d.split(":")[0]] += 1
    return {
        **header,
        "n_draws": n,
        "capabilities": rows,
        "least_capability": dict(least),
        "monotone": monotone,
        "failure_histograms": _histograms(records),
        "release_census": dict(census),
        "discarded_draws": {"total": sum(r["n_discarded"] for r in records), **discarded},
        "draw_wall_time_mean": float(np.mean([r["wall_time"] for r in records])) if n else None,
    }


def _table(s: dict) -> str:
    m = s["machine"]
    lines = [
        "# Reachable set of the wide task family",
        "",
        f"`{s['command']}` at commit {m['commit']}, {s['finished']} UTC, on {m['platform']} "
        f"({m['processor']}, {m['cpus']} CPUs, {s.get('backend', 'serial')}); "
        f"wall time {s['wall_time']:.0f} s "
        f"for {s['n_draws']} draws (seeds {s['seed0']}..{s['seed0'] + s['n_draws'] - 1}, mean "
        f"{s['draw_wall_time_mean']:.1f} s per draw{s['resumed_note']}).",
        f"Config `{s['config']}` (SHA-256 {s['config_sha256'][:12]}): "
        + ", ".join(f"{k}={v}" for k, v in s["settings"].items())
        + ".",
        "",
        "| capability | solved | fraction | incomplete searches | mean evaluations | "
        "mean wall [s] |",
        "|---|---|---|---|---|---|",
    ]
    for r in s["capabilities"]:
        if not r["implemented"]:
            lines.append(f"| {r['label']} | not yet implemented | | | | |")
            continue
        lines.append(
            f"| {r['label']} | {r['solved']}/{s['n_draws']} | {r['fraction']:.3f} | "
            f"{r['incomplete_searches']} | {r['evaluations_mean']:.0f} | "
            f"{r['wall_time_mean']:.2f} |"
        )
    lines += [
        "",
        "Least capability that solves each draw: "
        + ", ".join(f"{k} {v}" for k, v in sorted(s["least_capability"].items())),
        "",
        "Per draw, (i) solved implies (ii) solved: "
        f"{s['monotone']['rolling_1 within rolling_grasps']}; (i) solved implies (iii) solved: "
        f"{s['monotone']['rolling_1 within modes']}.",
        "",
        "## Failing condition of the best attempt, unsolved draws",
        "",
        "The best attempt of a capability is the one that got furthest along the nominal path "
        "(path progress: the fraction of the straight line from start to goal pose covered when "
        "it failed, through the quintic time scaling of its segment); its time is the plan's.",
        "",
    ]
    for key, rows in s["failure_histograms"].items():
        label = next(c.label for c in CAPABILITIES if c.key == key)
        lines += [
            f"**{label}**",
            "",
            "| failure (link) | draws | median time [s] | median path progress |",
            "|---|---|---|---|",
        ]
        for r in rows:
            tm = "" if r["time_median"] is None else f"{r['time_median']:.3f}"
            pm = "" if r["progress_median"] is None else f"{r['progress_median']:.3f}"
            lines.append(f"| {r['failure']} | {r['count']} | {tm} | {pm} |")
        lines.append("")
    census = dict(s.get("release_census") or {})
    if census:
        states = census.pop("states", 0)
        lines += [
            "## Releases the (vii) search met",
            "",
            f"Over {states} decision states with three or more contacts that the (vii) searches "
            "visited on the draws (vi) leaves unsolved, every release that passes the counting "
            "conditions (22)-(23), by verdict (`mode_refusal`: (22)-(28) and eq. 32 of the "
            "remaining contacts; ADMITTED releases were stepped, and a released link that "
            "touches again at once fails there with RELEASE_REFUSED):",
            "",
            "| verdict | releases |",
            "|---|---|",
            *(f"| {k} | {v} |" for k, v in sorted(census.items(), key=lambda kv: -kv[1])),
            "",
        ]
    d = s["discarded_draws"]
    lines += [
        f"Draws discarded before the kept ones (no admissible initial grasp): {d['total']}.",
        "",
        "Links: 0 finger 1 link 1, 1 finger 1 link 2, 2 finger 2 link 1, 3 finger 2 link 2; link "
        "None is a condition of the whole mode (a pre-check at a switch, the torque limit). "
        "EQ23_CONSTRAINT_COUNT on a first link is a contact event whose forced new mode (today's "
        "rule: the touching link joins) violates eq. 23.",
        "",
    ]
    return "\n".join(lines)


def _plot(records: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = {
        "rolling_1": "tab:blue", "rolling_grasps": "tab:green", "modes": "tab:orange",
        "modes_grasps": "tab:red", "event_decisions": "tab:purple", "redundancy": "tab:brown",
        "switch_on_move": "tab:pink", "regrasp": "tab:olive",
    }  # fmt: skip
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    groups = collections.defaultdict(list)
    for r in records:
        groups[least_capability(r)].append((r["x_goal"] * 100, r["phi_goal_deg"]))
    for cap in CAPABILITIES:
        if cap.key in groups:
            xy = np.array(groups[cap.key])
            ax.scatter(xy[:, 0], xy[:, 1], s=18, c=colours.get(cap.key, "k"),
                       label=f"{cap.label.split(' ')[0]} {len(xy)}")  # fmt: skip
    if None in groups:
        xy = np.array(groups[None])
        ax.scatter(xy[:, 0], xy[:, 1], s=18, c="0.65", label=f"unsolved {len(xy)}")
    ax.set_xlabel("goal x [cm]")
    ax.set_ylabel("goal angle phi [deg]")
    ax.set_title("Wide family: least capability that solves each draw")
    ax.legend(fontsize=8, loc="upper right", title="least capability", title_fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


_CSV_FIELDS = [
    "seed", "x_start", "z_start", "phi_start_deg", "x_goal", "z_goal", "phi_goal_deg",
    "z_goal_clearance", "a", "b", "object_mass", "mu", "link_radius", "n_discarded",
    "n_admissible_grasps", "n_grasps_tried", "derived_rolling_reach", "least_capability",
    "wall_time",
]  # fmt: skip


def plan_text(plan: dict | None) -> str:
    """``grasp g: modes @ switch times [null levels] (touches)``, or which lever it came from."""
    if plan is None:
        return ""
    if "inherited" in plan:
        return f"as {plan['inherited']}"
    text = f"grasp {plan['grasp']}: {' '.join(plan['modes'])} @ " + " ".join(
        f"{t:g}" for t in plan["switch_times"]
    )
    if any(plan.get("null_motions", ())):
        text += " null " + " ".join(f"{v:g}" for v in plan["null_motions"])
    if plan.get("touches"):
        text += f" ({plan['touches']} touch stops)"
    return text


def _write_csv(records: list[dict], path: Path) -> None:
    keys = [c.key for c in CAPABILITIES if c.run is not None]
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        extra = []
        for k in keys:
            extra += [f"{k}_solved", f"{k}_failure", f"{k}_link", f"{k}_time", f"{k}_progress",
                      f"{k}_evaluations",
                      f"{k}_wall_time", f"{k}_plan"]  # fmt: skip
        w.writerow(_CSV_FIELDS + extra)
        for r in records:
            row = [r.get(f) for f in _CSV_FIELDS[:-2]] + [
                least_capability(r) or "unsolved",
                r["wall_time"],
            ]
            for k in keys:
                lev = r["levers"][k]
                f = lev["failure"] or {}
                plan = lev["plan"]
                ptxt = plan_text(plan)
                row += [int(lev["solved"]), f.get("name", ""), f.get("link", ""),
                        f.get("time", ""), f.get("progress", ""), lev["n_evaluations"],
                        round(lev["wall_time"], 3), ptxt]  # fmt: skip
            w.writerow(row)


def run(
    cfg: dict,
    out: str | Path,
    command: str,
    progress: bool = True,
    part: range | None = None,
    backend=None,
) -> dict:
    """Run the study with a checked config (:func:`_check_config`) and write the outputs.

    Every draw is one unit of :func:`experiments.sweep.run_units` (in process, or Ray tasks
    with ``backend``), its record appended to ``records.jsonl`` as it finishes. A draw that
    raises does not stop the others; the study then raises ``RuntimeError`` naming it instead
    of writing a table with a draw missing, and a rerun retries only the missing draws.

    ``part``: only these seeds of the config's (a shard, whose ``records.jsonl`` concatenated
    with the other shards' into one directory make a full run there resume every draw).
    """
    from experiments.provenance import file_sha256, machine_info, utc_now
    from experiments.sweep import Backend, Unit, run_units

    start = time.perf_counter()
    out = Path(out)
    settings = _check_config(cfg)
    sha = file_sha256(cfg["path"]) if Path(cfg["path"]).is_file() else ""
    seeds = list(range(settings["seed0"], settings["seed0"] + settings["n_draws"]))
    if part is not None:
        outside = [s for s in part if s not in seeds]
        if outside or not len(part):
            raise ValueError(
                f"--seeds must be a non-empty range within the config's seeds "
                f"{seeds[0]}..{seeds[-1]}, got {part.start}:{part.stop}"
            )
        seeds = list(part)
    key = {"config_sha256": sha, "quick": cfg.get("quick", False), "settings": settings}
    jl = out / "records.jsonl"
    done: dict[int, dict] = {}
    if jl.is_file():
        mine = [r for r in read_records(jl) if r.get("key") == key and r["seed"] in seeds]
        done = {r["seed"]: r for r in mine}
    with jl.open("w") as fh:
        for rec in done.values():
            fh.write(json.dumps(rec) + "\n")
    todo = [s for s in seeds if s not in done or not _complete(done[s])]
    resumed = len(seeds) - len(todo)
    completed = sum(s in done for s in todo)  # records with levers missing: only those run
    prior_wall = sum(rec["wall_time"] for rec in done.values())

    def store(outcome) -> None:  # as each draw finishes, in completion order
        if outcome.ok:
            rec = dict(outcome.result, key=key)
            done[rec["seed"]] = rec
            with jl.open("a") as fh:
                fh.write(json.dumps(rec) + "\n")

    units = [Unit(f"seed={s}", evaluate_draw, (s, settings, done.get(s))) for s in todo]
    outcomes = run_units(units, backend, desc="reachable set", progress=progress,
                         on_outcome=store)  # fmt: skip
    failed = {o.key: o.error.splitlines()[0] for o in outcomes if not o.ok}
    if failed:
        raise RuntimeError(
            f"{len(failed)} draws raised (their records are not written; a rerun retries them): "
            + "; ".join(f"{k}: {v}" for k, v in failed.items())
        )
    records = [done[s] for s in seeds]
    with jl.open("w") as fh:  # one line per draw again
        for rec in records:
            fh.write(json.dumps(rec) + "\n")
    wall = time.perf_counter() - start
    header = {
        "command": command,
        "config": cfg["path"],
        "config_sha256": sha,
        "quick": cfg.get("quick", False),
        "settings": settings,
        "seed0": settings["seed0"],
        "machine": machine_info(),
        "finished": utc_now(),
        "wall_time": wall + prior_wall,
        "resumed": resumed,
        "backend": (backend or Backend()).describe(),
        "resumed_note": (
            f"; {resumed} draws resumed from records.jsonl"
            + (f" and {completed} completed with their missing levers" if completed else "")
            + ", their earlier wall time included"
            if resumed or completed
            else ""
        ),
    }
    summary = _summary(records, cfg, header)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    (out / "table.md").write_text(_table(summary))
    _write_csv(records, out / "records.csv")
    _plot(records, out / "goal_poses.png")
    return summary


@study_main
def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status."""
    from experiments import experiment_parser, study_command
    from experiments.sweep import add_backend_arguments, backend_from_args
    from wag_gym.cli import writable_dir
    from wag_gym.evaluation.config import load_config

    parser = experiment_parser("reachable_set", __doc__, REACHABLE_CONFIG, "results/reachable_set")
    parser.add_argument(
        "--seeds", default=None, metavar="A:B", help="only seeds A..B-1 of the config (a shard)"
    )
    add_backend_arguments(parser)
    args = parser.parse_args(argv)
    cfg = load_config(args.config, CONFIG_KEYS, args.quick)
    _check_config(cfg)
    out = writable_dir(args.out)
    command = study_command("reachable_set", args, cfg, REACHABLE_CONFIG)
    part = None
    if args.seeds is not None:
        a, sep, b = args.seeds.partition(":")
        if not (sep and a.strip().isdigit() and b.strip().isdigit()):
            raise ValueError(f"--seeds must be A:B with integers A < B, got {args.seeds!r}")
        part = range(int(a), int(b))
        command += f" --seeds {args.seeds}"
    backend = backend_from_args(args)
    s = run(cfg, out, command, progress=not args.no_progress, part=part, backend=backend)
    fr = ", ".join(
        f"{r['key']} {r['solved']}/{s['n_draws']}" for r in s["capabilities"] if r["implemented"]
    )
    print(f"wrote {args.out}/table.md ({s['wall_time']:.1f} s): {fr}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
