"""A critic of the agents' decisions learned from the branches of the encoding's searches.

    python -m experiments.segment_critic [--config experiments/configs/segment_critic.yaml]
        [--out results/segment_critic] [--runs runs/segment_critic] [--quick] [--resume]
        [--ray [--workers N]]

The clones of :mod:`experiments.clone_agent` learn the one action per decision state that the
encoding's bound kept; their own plan is right on 15-18 of the tier's 28 held-out tasks. The
same searches solved many more segments than they kept, and the model refused most of them:
labels the plans do not carry. This script learns them (:mod:`agents.critic`):

1. **Branches.** On the tier's train split and on the wide family's draws ``wide_seeds`` (as
   the clones' demonstrations, outside the reachable-set study's draws ``0 .. 199``), the
   branch and bound over the encoding's actions (:func:`baselines.search.decision_search` with
   its time bins and null levels, ``max_evaluations`` segments, model physics), recording at
   every decision state it expands the observation and, for every child it solved, the
   encoded action and whether the model refused the segment (its ``on_children`` hook). The
   same on the held-out split, for the critic's calibration only (never fitted). One sweep
   unit per task (``OUT/units.jsonl`` to resume).
2. **Critics.** Per ``critic_seeds`` seed, a :class:`agents.critic.SegmentCritic` fitted to the
   train samples (:func:`agents.critic.fit_critic`), saved to ``RUNS/seed_{k}``; its loss and,
   on the train and held-out samples, the failure rate, its accuracy and its recall and
   precision of the refusals at ``threshold``.
3. **Agents.** Each agent of ``agents`` (a run directory, or a list of them: an ensemble) alone
   and guiding each search of ``guided`` (:class:`baselines.policies.GuidedPolicy`), without
   and with the first critic (:class:`agents.critic.CriticFilter`, each of ``filters``: all
   the allowed actions reordered, or ``within`` the agent's first few), on the held-out split
   in model physics: successes, the mean cost of the successes, the segments the search solved
   and the decision time per task.

Outputs in ``--out``: ``table.md`` and ``summary.json`` (machine, commit, config, wall times).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from experiments import CONFIG_DIR, study_main

__all__ = ["branch_unit", "run", "main"]

DEFAULT_CONFIG = CONFIG_DIR / "segment_critic.yaml"
CONFIG_KEYS = (
    "env_id",
    "max_evaluations",
    "wide_seeds",
    "tier_tasks",
    "eval_tasks",
    "critic_seeds",
    "net_arch",
    "epochs",
    "batch_size",
    "learning_rate",
    "threshold",
    "filters",
    "agents",
    "guided",
)
#: The GuidedPolicy arguments a ``guided`` entry may set (``lookahead`` is its budget).
GUIDED_KEYS = ("lookahead", "top_k", "first_found", "improve")


def branch_unit(spec: dict) -> dict:
    """One task's branches: the encoding's branch and bound, every solved child recorded.

    Args:
        spec: ``env_id``, ``max_evaluations``, ``source`` (``"tier"``: task ``seed`` of the
            tier; ``"wide"``: draw ``seed`` of the wide family, from its derived grasp) and
            ``seed``.

    Returns:
        ``obs`` (per expanded decision state, its observation), ``samples`` (per solved child,
        ``[state, action, failed]``: the state's row of ``obs``, the encoded action, 1 when
        the model refused the segment), and the search's ``found``, ``n_evaluations`` and
        ``wall_time``.
    """
    from baselines.search import decision_search
    from experiments.clone_agent import model_env
    from wag_gym.envs.encodings import bin_fractions, encode_discrete
    from wag_gym.envs.task_family import seeded_wide_task
    from wag_gym.evaluation.policy import null_level

    if spec["source"] == "tier":
        options = {"task_seed": spec["seed"]}
    else:
        draw = seeded_wide_task(spec["seed"])
        options = {"task": draw.task, "grasp": draw.grasp}
    env = model_env(spec["env_id"])
    bins, levels = env.get_wrapper_attr("bins"), env.get_wrapper_attr("null_levels")
    env.reset(options=options)
    obs: list = []
    samples: list = []

    def record(twin, evaluated: list) -> None:
        state = len(obs)
        obs.append([float(v) for v in twin.observe()])
        for (mode, params), info in evaluated:
            level = null_level((mode, params))
            action = encode_discrete(mode, float(params[0]), bins, level, levels)
            samples.append([state, action, int(info["failure_code"] != 0)])

    plan = decision_search(
        env.unwrapped,
        null_levels=levels,
        max_evaluations=spec["max_evaluations"],
        fractions=bin_fractions(bins),
        on_children=record,
    )
    return {"obs": obs, "samples": samples, "found": plan.found,
            "n_evaluations": plan.n_evaluations, "wall_time": plan.wall_time}  # fmt: skip


def _check_config(cfg: dict) -> dict:
    from experiments.clone_agent import check_wide_seeds
    from wag_gym.evaluation.config import UsageError

    missing = [k for k in CONFIG_KEYS if k not in cfg]
    if missing:
        raise UsageError(f"config {cfg['path']!r} lacks {', '.join(missing)}")
    check_wide_seeds(cfg["wide_seeds"])
    seeds = cfg["critic_seeds"]
    if not (isinstance(seeds, list) and seeds and all(
            isinstance(k, int) and not isinstance(k, bool) and k >= 0 for k in seeds)):  # fmt: skip
        raise UsageError(f"critic_seeds must be a non-empty list of integers >= 0, got {seeds!r}")
    t = cfg["threshold"]
    if not (isinstance(t, (int, float)) and not isinstance(t, bool) and 0 < t <= 1):
        raise UsageError(f"threshold must be a probability in (0, 1], got {t!r}")
    agents = cfg["agents"]
    if not isinstance(agents, list) or any(
        not (isinstance(a, str) or (isinstance(a, list) and len(a) >= 2
                                    and all(isinstance(r, str) for r in a)))
        for a in agents
    ):  # fmt: skip
        raise UsageError(
            f"agents must list run directories or lists of two or more (an ensemble), got "
            f"{agents!r}"
        )
    filters = cfg["filters"]
    if (
        not isinstance(filters, list)
        or not filters
        or any(not isinstance(f, dict) or set(f) - {"within"} for f in filters)
    ):
        raise UsageError(
            f"filters must list mappings with optionally within (CriticFilter's), got {filters!r}"
        )
    guided = cfg["guided"]
    if not isinstance(guided, list) or any(
        not isinstance(g, dict) or "lookahead" not in g or set(g) - set(GUIDED_KEYS) for g in guided
    ):
        raise UsageError(
            f"guided must list mappings with lookahead and optionally "
            f"{', '.join(GUIDED_KEYS[1:])}, got {guided!r}"
        )
    return cfg


def _samples(rows: list[dict]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The rows' states and samples as arrays ``(obs, state_index, actions, failed)``."""
    obs, idx, act, fail = [], [], [], []
    for r in rows:
        base = len(obs)
        obs += r["obs"]
        for state, action, failed in r["samples"]:
            idx.append(base + state)
            act.append(action)
            fail.append(failed)
    return (np.array(obs, dtype=np.float32).reshape(len(obs), -1), np.array(idx, dtype=np.int64),
            np.array(act, dtype=np.int64), np.array(fail, dtype=bool))  # fmt: skip


def calibration(critic, data: tuple, threshold: float) -> dict:
    """The critic on ``data`` (:func:`_samples`): the samples, their failure rate and, at
    ``threshold``, the accuracy and the recall and precision of the refusals."""
    obs, idx, act, fail = data
    if len(idx) == 0:
        return {"samples": 0}
    import torch as th

    with th.no_grad():
        p = th.sigmoid(critic.logits(obs)).numpy()[idx, act]
    said = p >= threshold
    return {
        "samples": int(len(idx)),
        "failure_rate": float(fail.mean()),
        "accuracy": float((said == fail).mean()),
        "recall": float((said & fail).sum() / max(fail.sum(), 1)),
        "precision": float((said & fail).sum() / max(said.sum(), 1)),
    }


def _agent(spec, name: str):
    from wag_gym.evaluation.sb3 import load_agent, load_ensemble

    if isinstance(spec, list):
        return load_ensemble(spec, name=name)
    return load_agent(spec, name=name)


def _guided_label(g: dict) -> str:
    label = f"lookahead {g['lookahead']}"
    if not g.get("first_found", True):
        label = f"branch and bound {g['lookahead']}"
    if g.get("top_k") is not None:
        label += f" top {g['top_k']}"
    if g.get("improve") is not None:
        label += f" improving {g['improve']}"
    return label


def run(cfg: dict, out: Path, runs: Path, command: str, backend=None, resume: bool = False,
        progress: bool = True) -> dict:  # fmt: skip
    """Run the three steps with a checked config and write the outputs (module docstring).

    Raises:
        RuntimeError: if a task's unit raised (the others are in ``units.jsonl``).
    """
    import torch

    from agents.critic import CriticFilter, fit_critic
    from baselines.policies import GuidedPolicy
    from experiments.agent_limits import evaluate_on_tier
    from experiments.clone_agent import model_env
    from experiments.provenance import study_provenance
    from experiments.segment_critic import branch_unit  # by reference, also from __main__
    from experiments.sweep import Backend, Unit, UnitStore, run_units_checked
    from wag_gym.envs.task_family import dexterous_split
    from wag_gym.evaluation.config import display_path

    torch.set_num_threads(1)
    start = time.perf_counter()
    backend = backend or Backend()
    store = UnitStore(out / "units.jsonl").start(resume)
    base = {"env_id": cfg["env_id"], "max_evaluations": cfg["max_evaluations"]}
    train = list(dexterous_split("train"))[: cfg["tier_tasks"]]
    held = list(dexterous_split("held_out"))[: cfg["eval_tasks"]]
    wide = list(range(*cfg["wide_seeds"]))
    units = [Unit(f"tier|{s}", branch_unit, ({**base, "source": "tier", "seed": s},))
             for s in train + held]  # fmt: skip
    units += [Unit(f"wide|{s}", branch_unit, ({**base, "source": "wide", "seed": s},))
              for s in wide]  # fmt: skip
    rows, report = run_units_checked(units, backend, store, desc="branches", progress=progress)
    n_train = len(train)
    fitted = _samples(rows[:n_train] + rows[n_train + len(held) :])
    held_data = _samples(rows[n_train : n_train + len(held)])
    branch_time = time.perf_counter() - start

    t0 = time.perf_counter()
    env = model_env(cfg["env_id"])
    n_actions = int(env.action_space.n)
    critics, fits = [], {}
    for seed in cfg["critic_seeds"]:
        critic, losses = fit_critic(
            *fitted, n_actions=n_actions, net_arch=cfg["net_arch"], epochs=cfg["epochs"],
            batch_size=cfg["batch_size"], learning_rate=cfg["learning_rate"], seed=seed,
        )  # fmt: skip
        fits[seed] = {
            "run": display_path(runs / f"seed_{seed}"),
            "loss_first": losses[0],
            "loss_last": losses[-1],
            "train": calibration(critic, fitted, cfg["threshold"]),
            "held_out": calibration(critic, held_data, cfg["threshold"]),
        }
        info = {"env_id": cfg["env_id"], "seed": seed, "command": command,
                "config": display_path(cfg["path"])}  # fmt: skip
        critic.save(runs / f"seed_{seed}", info=info)
        critics.append(critic)
    fit_time = time.perf_counter() - t0

    t0 = time.perf_counter()
    table = {}
    for spec in cfg["agents"]:
        name = "ensemble of " + ", ".join(spec) if isinstance(spec, list) else spec
        for variant in [None, *cfg["filters"]]:
            agent = _agent(spec, name)
            if variant is not None:
                agent = CriticFilter(agent, critics[0], cfg["threshold"], variant.get("within"))
            label = agent.name
            table[label] = evaluate_on_tier(agent, held)
            for g in cfg["guided"]:
                options = {k: g[k] for k in GUIDED_KEYS[1:] if k in g}
                policy = GuidedPolicy(agent, max_evaluations=g["lookahead"], **options)
                table[f"{label} + {_guided_label(g)}"] = evaluate_on_tier(policy, held)
    summary = {
        **study_provenance(command, cfg, CONFIG_KEYS),
        "backend": report.backend,
        "resumed": report.resumed,
        "unit_wall_time": report.unit_wall_time,
        "branch_wall_time": branch_time,
        "fit_wall_time": fit_time,
        "evaluation_wall_time": time.perf_counter() - t0,
        "wall_time": time.perf_counter() - start,
        "tasks": {"tier_train": len(train), "held_out": len(held), "wide": len(wide)},
        "states": {"fitted": int(len(fitted[0])), "held_out": int(len(held_data[0]))},
        "critics": fits,
        "rows": table,
    }
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=str) + "\n")
    (out / "table.md").write_text(_table(summary))
    return summary


def _table(s: dict) -> str:
    from experiments.provenance import provenance_line

    t = s["tasks"]
    lines = [
        "# A critic of the agents' decisions, learned from the searches' branches",
        "",
        provenance_line(s) + f" (branches {s['branch_wall_time']:.0f} s, {s['resumed']} units "
        f"resumed, {s['unit_wall_time']:.0f} s of unit time; critics "
        f"{s['fit_wall_time']:.0f} s; agents {s['evaluation_wall_time']:.0f} s). Config "
        f"`{s['config']}` (SHA-256 {s['config_sha256'][:12]}): "
        + ", ".join(f"{k}={v}" for k, v in s["settings"].items())
        + ".",
        "",
        f"Branches: the encoding's branch and bound (model physics) on the tier's "
        f"{t['tier_train']} train tasks and {t['wide']} wide-family draws, fitted "
        f"({s['states']['fitted']} decision states), and on the {t['held_out']} held-out tasks "
        f"({s['states']['held_out']} states; calibration only, never fitted).",
        "",
        "| critic | loss first -> last | samples | refused | accuracy | recall of refusals | "
        "precision of refusals |",
        "|---|---|---|---|---|---|---|",
    ]
    for seed, c in s["critics"].items():
        for split in ("train", "held_out"):
            k = c[split]
            if not k["samples"]:
                continue
            lines.append(
                f"| seed {seed}, {split.replace('_', '-')} | {c['loss_first']:.3f} -> "
                f"{c['loss_last']:.3f} | {k['samples']} | {100 * k['failure_rate']:.1f} % | "
                f"{100 * k['accuracy']:.1f} % | {100 * k['recall']:.1f} % | "
                f"{100 * k['precision']:.1f} % |"
            )
    lines += [
        "",
        f"The agents on the held-out split ({t['held_out']} tasks) in model physics, without and "
        "with the first critic: successes, the mean cost of the successes, the segments their "
        "search solved and the decision time per task (in a sweep, not quiet: "
        "`experiments.speed.decisions` times them on one quiet core).",
        "",
        "| policy | success | cost | segments solved | decision time |",
        "|---|---|---|---|---|",
    ]
    for label, r in s["rows"].items():
        cost = "-" if r["cost"] is None else f"{r['cost']:.2f}"
        lines.append(
            f"| {label} | {r['success']}/{r['n']} | {cost} | {r['segments']:.1f} | "
            f"{1000 * r['decision_time']:.1f} ms |"
        )
    return "\n".join(lines) + "\n"


@study_main
def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status."""
    from experiments import experiment_parser, study_command
    from experiments.sweep import add_backend_arguments, backend_from_args
    from wag_gym.cli import writable_dir
    from wag_gym.evaluation.config import load_config

    parser = experiment_parser("segment_critic", __doc__, DEFAULT_CONFIG, "results/segment_critic")
    parser.add_argument("--runs", default="runs/segment_critic", help="the critics' directories")
    add_backend_arguments(parser, store="OUT/units.jsonl")
    args = parser.parse_args(argv)
    cfg = _check_config(load_config(args.config, CONFIG_KEYS, args.quick))
    out, runs = writable_dir(args.out), writable_dir(args.runs, "--runs")
    command = study_command("segment_critic", args, cfg, DEFAULT_CONFIG)
    s = run(cfg, out, runs, command, backend_from_args(args), args.resume,
            not args.no_progress)  # fmt: skip
    c = next(iter(s["critics"].values()))["held_out"]
    print(f"wrote {out}/table.md: the critic's held-out accuracy "
          f"{100 * c.get('accuracy', float('nan')):.1f} % ({s['wall_time']:.0f} s)")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
