"""HybridPPO against PPO on the argmax Box encoding, on the toy with a known optimum.

    python -m experiments.hybrid_toy [--steps 5000] [--seeds 0 1 2] [--out results/hybrid_toy]

Trains both agents of :mod:`agents.hybrid.toy` (HybridPPO on the toy's native hybrid action,
PPO on ``BoxActions(toy)``: 16 mode scores decoded by a masked argmax and one switching
parameter shared by all modes) for the same step budget, seeds and hyperparameters
(:data:`agents.hybrid.toy.TOY_HYPER`), and scores each deterministically on all 15 subsets of
available choices: the fraction on which it takes the best choice with its parameter within
0.05 of the optimum, the fraction with the right choice, and the mean regret (optimal reward
minus reward; the best reward is 1). The headline row uses :data:`TOY_HYPER`; the other rows
change one setting for both agents at once, to show how much of the gap is that setting's.
Prints the tables and writes ``{out}/table.md`` and ``{out}/runs.csv`` (one row per run).
Single-threaded; about 2 minutes on one core (133 s measured).
"""

from __future__ import annotations

import csv
import sys
import time
from collections.abc import Sequence

import numpy as np

from experiments.provenance import machine_info, utc_now
from wag_gym.cli import ArgumentParser, report, writable_dir

#: (label, overrides of TOY_HYPER): the headline first, then one change each.
SETTINGS = (
    ("headline (TOY_HYPER)", {}),
    ("log_std_init -0.5", {"policy_kwargs": {"net_arch": [64, 64], "log_std_init": -0.5}}),
    ("learning_rate 3e-4", {"learning_rate": 3e-4}),
    ("n_epochs 5", {"n_epochs": 5}),
)
COLUMNS = (
    "setting",
    "encoding",
    "seed",
    "steps",
    "optimal_rate",
    "right_choice_rate",
    "mean_regret",
    "max_param_error",
    "train_s",
)


def run(steps: int, seeds: Sequence[int]) -> list[dict]:
    """Every setting x encoding x seed: train, score, time; one row each (:data:`COLUMNS`)."""
    from agents.hybrid.toy import TOY_ENCODINGS, score_model, train_toy

    rows = []
    for label, overrides in SETTINGS:
        for encoding in TOY_ENCODINGS:
            for seed in seeds:
                start = time.perf_counter()
                model = train_toy(encoding, steps, seed, **overrides)
                elapsed = time.perf_counter() - start
                score = score_model(model)
                rows.append(
                    {
                        "setting": label,
                        "encoding": encoding,
                        "seed": seed,
                        "steps": steps,
                        "optimal_rate": score.optimal_rate,
                        "right_choice_rate": score.right_choice_rate,
                        "mean_regret": score.mean_regret,
                        "max_param_error": score.max_param_error,
                        "train_s": elapsed,
                    }
                )
                print(
                    f"{label:22s} {encoding:6s} seed {seed}: optimal {score.optimal_rate:.2f}, "
                    f"right choice {score.right_choice_rate:.2f}, regret {score.mean_regret:.4f} "
                    f"({elapsed:.1f} s)",
                    flush=True,
                )
    return rows


def _cell(rows: list[dict], key: str, digits: int) -> str:
    values = [r[key] for r in rows]
    seeds = ", ".join(f"{v:.{digits}f}" for v in values)
    return f"{np.mean(values):.{digits}f} ({seeds})"


def table(rows: list[dict], steps: int, seeds: Sequence[int], wall: float) -> str:
    """The Markdown report: the command, the machine, then one line per setting x encoding."""
    info = machine_info()
    names = {"hybrid": "HybridPPO, native hybrid action", "box": "PPO, argmax Box encoding"}
    lines = [
        "# HybridPPO vs the argmax Box encoding on the hybrid toy",
        "",
        f"`python -m experiments.hybrid_toy --steps {steps} --seeds "
        f"{' '.join(map(str, seeds))}` at commit {info['commit'] or 'unknown'}, {utc_now()}; "
        f"{info['platform']}, {info['cpus']} CPU(s) visible, one torch thread; wall time "
        f"{wall:.0f} s.",
        "",
        f"Budget: {steps} environment steps (one-step episodes) per run, seeds "
        f"{', '.join(map(str, seeds))}. Toy: 4 choices, rewards 1.0/0.85/0.7/0.55 at targets "
        "0.15/0.85/0.4/0.65, penalty 8 (x - target)^2, a random non-empty subset available per "
        "episode. Scores on all 15 subsets, deterministic actions: *optimal* = best available "
        "choice with |x - target| <= 0.05; regret = optimal reward - reward. Mean over seeds "
        "(per seed in brackets).",
        "",
        "| setting | agent | optimal | right choice | mean regret | train time per run |",
        "|---|---|---|---|---|---|",
    ]
    for label, _ in SETTINGS:
        for encoding in names:
            sub = [r for r in rows if r["setting"] == label and r["encoding"] == encoding]
            lines.append(
                f"| {label} | {names[encoding]} | {_cell(sub, 'optimal_rate', 2)} | "
                f"{_cell(sub, 'right_choice_rate', 2)} | {_cell(sub, 'mean_regret', 4)} | "
                f"{np.mean([r['train_s'] for r in sub]):.1f} s |"
            )
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status."""
    parser = ArgumentParser(
        prog="python -m experiments.hybrid_toy", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--steps", type=int, default=5000, help="steps per run (default 5000)")
    parser.add_argument(
        "--seeds", type=int, nargs="+", default=[0, 1, 2], help="seeds (default 0 1 2)"
    )
    parser.add_argument(
        "--out", default="results/hybrid_toy", help="output directory (default results/hybrid_toy)"
    )
    try:
        args = parser.parse_args(argv)
        if args.steps < 1:
            raise ValueError(f"--steps must be >= 1, got {args.steps}")
        out = writable_dir(args.out, "--out")
    except (ValueError, OSError) as exc:
        return report(exc)
    start = time.perf_counter()
    rows = run(args.steps, args.seeds)
    text = table(rows, args.steps, args.seeds, time.perf_counter() - start)
    with (out / "runs.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    (out / "table.md").write_text(text)
    print(text)
    print(f"wrote {out / 'table.md'} and {out / 'runs.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
