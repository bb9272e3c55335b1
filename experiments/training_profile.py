"""The training profile (the benchmark's ``--full``): retrain every agent on several seeds,
learning curves, shipped agents.

    python -m experiments.benchmark --full [--runs runs/full] [--curves-out results/learning_curves]
        [--pretrained-dir agents/pretrained] [--reuse] [--quick]

Reads ``experiments/configs/training_profile.yaml`` and, top to bottom:

1. trains every algorithm of ``fixed`` on its fixed-task variant, once per seed, with
   :mod:`agents.train` (outputs ``{runs}/{algo}-{env id}-s{seed}/``);
2. ranks the algorithms of each fixed-task variant by their final evaluation (highest success
   rate, then lowest cost, mean over the seeds) and trains the winner of the variant named by
   each ``randomized`` entry's ``like`` (or the entry's own ``algo``) on that randomized variant
   (a randomized-family or a dexterous-tier id), once per seed;
3. writes the learning curves into ``--curves-out``: ``curves.csv`` (every evaluation row of
   every run), ``summary.md`` (final success and cost per algorithm, mean and spread over the
   seeds, training time, the profile's measured duration) and ``learning_curves_{group}.png``
   per group (fixed-task, randomized, dexterous: cost of the successful evaluation episodes and
   success rate against environment steps and against wall time; mean line, a band of one
   standard deviation over the seeds), with the zero-decision plans (``fixed``: all-rolling in
   one segment, ``fixed-4``: in four), the planner (it_max = 10) and the exhaustive grid on the
   same evaluation tasks and env as reference lines (cost and success);
4. copies the best seed of the best algorithm of every variant to
   ``{pretrained-dir}/{env id}/`` (model, config, versions, logs): the agents the benchmark ships.

The training evaluations use ``physics="model"`` (the configs' ``eval.physics``), so their costs
are model (planned) costs; the benchmark table reports the executed PyBullet costs.
``--reuse`` keeps runs whose ``model.zip`` already exists (an interrupted profile continues).
Every training run is one unit of :func:`experiments.sweep.run_units`: with ``--ray`` the runs
of a step train in parallel as Ray tasks, each reserving ``n_envs`` CPUs.
"""

from __future__ import annotations

import csv
import dataclasses
import datetime
import hashlib
import math
import shutil
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
import yaml

from agents import PRETRAINED_DIR, train
from agents.callbacks import EVAL_COLUMNS
from agents.config import run_settings
from agents.envs import eval_task_seeds
from agents.ship import ship_run
from experiments import CONFIG_DIR
from experiments.provenance import machine_info
from wag_gym.evaluation.config import UsageError, load_config
from wag_gym.evaluation.sb3 import ALGOS, get_algo

__all__ = [
    "PROFILE_CONFIG",
    "CURVE_COLUMNS",
    "TrainJob",
    "load_profile_config",
    "default_pretrained_dir",
    "run_full",
]

PROFILE_CONFIG = CONFIG_DIR / "training_profile.yaml"

#: Columns of ``curves.csv``.
CURVE_COLUMNS = ("algo", "env_id", "seed", *EVAL_COLUMNS)


#: Reference policies drawn on the cost panels (model costs on the evaluation tasks).
REFERENCES = (
    ("fixed", {"n_segments": 1}),
    ("fixed", {"n_segments": 4}),
    ("planner", {"it_max": 10, "seed": 0}),
    ("exhaustive", {"grid": 0.25}),
)


@dataclass(frozen=True)
class TrainJob:
    """One training run of the profile.

    Attributes:
        algo: Algorithm name (:data:`wag_gym.evaluation.sb3.ALGOS`).
        env_id: Environment id.
        seed: Seed.
        timesteps: Environment steps.
        sets: ``--set`` overrides.
    """

    algo: str
    env_id: str
    seed: int
    timesteps: int
    sets: tuple[str, ...] = ()

    @property
    def name(self) -> str:
        return f"{self.algo}-{self.env_id}-s{self.seed}"

    def argv(self, out: Path, n_envs: int) -> list[str]:
        """The :mod:`agents.train` command line of the job."""
        argv = ["--algo", self.algo, "--env-id", self.env_id, "--timesteps", str(self.timesteps)]
        argv += ["--n-envs", str(n_envs), "--seed", str(self.seed), "--out", str(out)]
        for item in self.sets:
            argv += ["--set", item]
        return argv


#: Keys of a training-profile config.
CONFIG_KEYS = ("seeds", "n_envs", "fixed", "randomized", "timesteps", "set", "set_algo")


def load_profile_config(path: str | Path = PROFILE_CONFIG, quick: bool = False) -> dict:
    """Read and validate the profile's config (see ``experiments/configs/training_profile.yaml``).

    Besides the runs (``fixed``, ``randomized``), ``timesteps`` (null: each entry's own) overrides
    every run's budget, ``set`` adds ``--set`` overrides to every run and ``set_algo`` per
    algorithm; the ``quick`` overlay uses them for the tests.

    Returns:
        ``{seeds, n_envs, fixed: [{algo, env_id, timesteps}], randomized: [{env_id, like,
        timesteps}], sets: {algo: [...]}, path, quick}``.

    Raises:
        UsageError: for a missing file, unknown keys, algorithms or ids, or a ``like`` that names
            no fixed-task variant of the config.
    """
    cfg = load_config(path, CONFIG_KEYS, quick)
    where = f"config {cfg['path']!r}"
    seeds = cfg.get("seeds") or [0]
    if not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds):
        raise UsageError(f"{where}: seeds must be integers >= 0, got {seeds!r}")
    fixed, randomized = list(cfg.get("fixed") or []), list(cfg.get("randomized") or [])
    if not fixed and not randomized:
        raise UsageError(f"{where} lists no runs")
    for e in fixed:
        if set(e) != {"algo", "env_id", "timesteps"}:
            raise UsageError(f"a fixed entry needs exactly algo, env_id, timesteps; got {e!r}")
        get_algo(e["algo"], e["env_id"])
    variants = {e["env_id"] for e in fixed}
    for e in randomized:
        if set(e) not in ({"env_id", "like", "timesteps"}, {"env_id", "algo", "timesteps"}):
            raise UsageError(
                "a randomized entry needs env_id, timesteps and one of like (a fixed env_id) or "
                f"algo; got {e!r}"
            )
        if "algo" in e:
            get_algo(e["algo"], e["env_id"])
        elif e["like"] not in variants:
            raise UsageError(f"randomized {e['env_id']}: like={e['like']!r} is not a fixed env_id")
    if cfg.get("timesteps") is not None:
        for e in fixed + randomized:
            e["timesteps"] = cfg["timesteps"]
    for e in fixed + randomized:
        if (
            isinstance(e["timesteps"], bool)
            or not isinstance(e["timesteps"], int)
            or (e["timesteps"] < 1)
        ):
            raise UsageError(f"timesteps must be an integer >= 1, got {e['timesteps']!r}")
    set_algo = cfg.get("set_algo") or {}
    sets = {a: [*(cfg.get("set") or []), *(set_algo.get(a) or [])] for a in ALGOS}
    return {
        "seeds": list(seeds),
        "n_envs": int(cfg.get("n_envs", 2)),
        "fixed": fixed,
        "randomized": randomized,
        "sets": sets,
        "path": cfg["path"],
        "quick": cfg["quick"],
    }


def default_pretrained_dir() -> Path:
    """Where the profile ships its best agents by default: the package's ``agents/pretrained``."""
    return PRETRAINED_DIR


def _read_evaluations(run_dir: Path) -> list[dict]:
    with (run_dir / "evaluations.csv").open() as fh:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def _score(rows: list[dict]) -> tuple[float, float]:
    """``(success rate, -cost)`` of a run's final evaluation (larger is better)."""
    last = rows[-1]
    cost = last["mean_cost"]
    return last["success_rate"], -cost if math.isfinite(cost) else -math.inf


def _algo_score(runs: dict[int, Path]) -> tuple[float, float]:
    """Mean final success over the seeds, then the mean final cost of the seeds that succeed."""
    scores = [_score(_read_evaluations(d)) for d in runs.values()]
    success = float(np.mean([s for s, _ in scores]))
    costs = [c for _, c in scores if math.isfinite(c)]
    return success, float(np.mean(costs)) if costs else -math.inf


def train_run(job: dict, run_dir: str, n_envs: int) -> float:
    """One unit of the profile: train ``TrainJob(**job)`` into ``run_dir`` afresh.

    Returns:
        Its wall time [s].
    """
    path = Path(run_dir)
    if path.exists():
        shutil.rmtree(path)  # evaluations.csv is appended to: start clean
    t0 = time.perf_counter()
    train.main(TrainJob(**job).argv(path, n_envs))
    return time.perf_counter() - t0


class _Trainer:
    """Runs the jobs as units of :func:`experiments.sweep.run_units` (in process or on Ray,
    each reserving ``n_envs`` CPUs), timing each; reused runs count their own logged wall time.
    A run that raises does not stop the others; the profile then raises ``RuntimeError``
    naming it, and a rerun with ``reuse`` trains only what is missing."""

    def __init__(self, cfg: dict, runs_dir: Path, reuse: bool, backend=None) -> None:
        from experiments.sweep import Backend

        self.cfg, self.runs_dir, self.reuse = cfg, runs_dir, reuse
        self.backend = backend or Backend()
        if self.backend.ray:
            self.backend = dataclasses.replace(self.backend, cpus_per_unit=cfg["n_envs"])
        self.durations: dict[str, float] = {}

    def job(self, algo: str, env_id: str, seed: int, timesteps: int) -> TrainJob:
        return TrainJob(algo, env_id, seed, timesteps, tuple(self.cfg["sets"][algo]))

    def run(self, jobs: list[TrainJob], desc: str) -> dict[tuple[str, str], dict[int, Path]]:
        from experiments.sweep import Unit, run_units

        units = []
        for job in jobs:
            run_dir = self.runs_dir / job.name
            if self.reuse and (run_dir / "model.zip").is_file():
                self.durations[job.name] = _read_evaluations(run_dir)[-1]["wall_time_s"]
            else:
                args = (dataclasses.asdict(job), str(run_dir), self.cfg["n_envs"])
                units.append(Unit(job.name, train_run, args))
        outcomes = run_units(units, self.backend, desc=desc)
        failed = {o.key: o.error.splitlines()[0] for o in outcomes if not o.ok}
        if failed:
            raise RuntimeError(
                f"{len(failed)} training runs raised (rerun with --reuse to train only those): "
                + "; ".join(f"{k}: {v}" for k, v in failed.items())
            )
        self.durations |= {o.key: o.result for o in outcomes}
        out: dict[tuple[str, str], dict[int, Path]] = {}
        for job in jobs:
            out.setdefault((job.algo, job.env_id), {})[job.seed] = self.runs_dir / job.name
        return out


def _best(runs: dict[tuple[str, str], dict[int, Path]], env_id: str) -> tuple[str, int, Path]:
    """The best algorithm on ``env_id`` (first in config order on ties) and its best seed."""
    candidates = [(algo, seeds) for (algo, e), seeds in runs.items() if e == env_id]
    algo, seeds = max(candidates, key=lambda c: _algo_score(c[1]))  # max keeps the first
    seed = max(seeds, key=lambda s: _score(_read_evaluations(seeds[s])))
    return algo, seed, seeds[seed]


def _references(run_dir: Path) -> dict[str, dict[str, float]]:
    """Model cost and success of :data:`REFERENCES` on a run's evaluation tasks, on the run's
    env (its family and decisions): ``{name: {"cost": mean over the successes, "success"}}``.
    The zero-decision plans (``fixed``) are the ones a learned agent must beat."""
    from baselines.policies import make_policy
    from wag_gym.evaluation.harness import evaluate

    config = yaml.safe_load((run_dir / "config.yaml").read_text())
    tasks = eval_task_seeds(config["env_id"], run_settings(config))
    out = {}
    for kind, params in REFERENCES:
        name = "fixed-4" if params.get("n_segments") == 4 else f"{kind} {params}"
        records = evaluate(make_policy(kind, **params), config["env_id"], tasks, physics="model")
        costs = [r.cost for r in records if r.success]
        out[name] = {
            "cost": float(np.mean(costs)) if costs else math.nan,
            "success": float(np.mean([r.success for r in records])),
        }
    return out


def _aligned(runs: dict[int, Path], column: str) -> tuple[np.ndarray, np.ndarray]:
    """The evaluation steps common to every seed and ``column`` there, shape (seeds, steps)."""
    tables = [_read_evaluations(d) for d in runs.values()]
    steps = sorted(set.intersection(*[{r["timesteps"] for r in t} for t in tables]))
    values = np.array([[{r["timesteps"]: r[column] for r in t}[s] for s in steps] for t in tables])
    return np.array(steps), values


def _plot_group(title: str, group: dict, references: dict[str, float], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), sharey="row")
    for (algo, env_id), runs in group.items():
        steps, cost = _aligned(runs, "mean_cost")
        _, success = _aligned(runs, "success_rate")
        _, wall = _aligned(runs, "wall_time_s")
        label = f"{algo} ({env_id}, {len(runs)} seeds)"
        for row, values in ((0, cost), (1, success)):
            with warnings.catch_warnings():  # a step where no seed succeeded stays NaN
                warnings.simplefilter("ignore", RuntimeWarning)
                mean, std = np.nanmean(values, axis=0), np.nanstd(values, axis=0)
            for col, x in ((0, steps), (1, wall.mean(axis=0))):
                ax = axes[row, col]
                (line,) = ax.plot(x, mean, marker=".", label=label if row + col == 0 else None)
                ax.fill_between(x, mean - std, mean + std, color=line.get_color(), alpha=0.2)
    for name, ref in references.items():
        style = {"ls": ":" if name.startswith("fixed") else "--", "lw": 0.9,
                 "color": "0.3" if "exh" in name else "0.6"}  # fmt: skip
        for row, value, text in (
            (0, ref["cost"], f"{name}: {ref['cost']:.2f}"),
            (1, ref["success"], f"{name}: {100 * ref['success']:.0f} %"),
        ):
            if not math.isfinite(value):
                continue
            for ax in axes[row]:
                ax.axhline(value, **style)
            axes[row, 1].annotate(
                text, (1.0, value), xycoords=("axes fraction", "data"), ha="right",
                va="bottom", fontsize=7,
            )  # fmt: skip
    axes[0, 0].set_ylabel("eval torque cost, successes (eq. 31) [N$^2$m$^2$s]")
    axes[1, 0].set_ylabel("eval success rate")
    axes[1, 0].set_xlabel("environment steps (decisions)")
    axes[1, 1].set_xlabel("wall time [s] (2 CPUs, mean over seeds)")
    for ax in axes.flat:
        ax.grid(lw=0.3)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(title + "\nmean over seeds, band: one standard deviation", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _fmt(value: float) -> str:
    return f"{value:.2f}" if math.isfinite(value) else "-"


def _fmt_mean_std(values: list[float], spec: str = ".2f") -> str:
    v = [x for x in values if math.isfinite(x)]
    if not v:
        return "-"
    return f"{np.mean(v):{spec}} \u00b1 {np.std(v, ddof=1) if len(v) > 1 else 0.0:{spec}}"


def _write_curves(cfg, runs, groups, refs, best, durations, total, out: Path) -> list[Path]:

    out.mkdir(parents=True, exist_ok=True)
    with (out / "curves.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CURVE_COLUMNS)
        for (algo, env_id), seeds in runs.items():
            for seed, run_dir in seeds.items():
                for r in _read_evaluations(run_dir):
                    w.writerow([algo, env_id, seed, *(f"{r[c]:.6g}" for c in EVAL_COLUMNS)])
    files = [out / "curves.csv"]
    for name, group in groups.items():
        if group:
            files.append(
                _plot_group(
                    f"Learning curves, {name} variants",
                    group,
                    refs[name],
                    out / f"learning_curves_{name}.png",
                )
            )
    m = machine_info()
    sha = hashlib.sha256(Path(cfg["path"]).read_bytes()).hexdigest()[:12]
    date = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    lines = [
        "# Learning curves (python -m experiments.benchmark --full)",
        "",
        f"- date: {date}",
        f"- machine: {m['platform']}, {m['processor']}, {m['cpus']} CPU(s), Python {m['python']}"
        + (f", commit {m['commit']}" if m["commit"] else ""),
        f"- config: `{cfg['path']}` (sha256 {sha})"
        + (" with the `quick` overrides" if cfg["quick"] else "")
        + f"; seeds {cfg['seeds']}, n_envs {cfg['n_envs']}",
        f"- measured duration of the training part of the profile: {total:.0f} s "
        f"({total / 60:.1f} min) for {len(durations)} runs",
        "",
        "Final evaluation of each run (physics `model`: model torque cost of eq. 31 over the "
        "successful episodes; fixed-task variants: the default task, randomized: the held-out "
        "tasks of the run's config), mean \u00b1 sample std over the seeds; training wall time "
        "per run, evaluations included.",
        "",
        "| algorithm | env id | seeds | steps | final success | final cost | best seed | "
        "train time per run [s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for (algo, env_id), seeds in runs.items():
        last = [_read_evaluations(d)[-1] for d in seeds.values()]
        times = [durations[TrainJob(algo, env_id, s, 0).name] for s in seeds]
        tag = " **(shipped)**" if best.get(env_id, ("",))[0] == algo else ""
        lines.append(
            f"| {algo}{tag} | {env_id} | {len(seeds)} | {int(last[0]['timesteps'])} | "
            f"{_fmt_mean_std([r['success_rate'] for r in last])} | "
            f"{_fmt_mean_std([r['mean_cost'] for r in last])} | "
            f"{best[env_id][1] if tag else '-'} | {_fmt_mean_std(times, '.0f')} |"
        )
    lines += [
        "",
        "References on the same evaluation tasks and env (model cost over the successful tasks, "
        "success rate); `fixed` and `fixed-4` are the zero-decision plans:",
        "",
    ]
    for name, ref in refs.items():
        lines += [
            f"- {name}: "
            + ", ".join(
                f"{k}: {_fmt(v['cost'])} ({100 * v['success']:.0f} %)" for k, v in ref.items()
            )
        ]
    lines += [
        "",
        "Figures: " + ", ".join(f"`{f.name}`" for f in files[1:]) + "; every row in `curves.csv`.",
        "",
    ]
    (out / "summary.md").write_text("\n".join(lines))
    return [*files, out / "summary.md"]


def _ship(best: dict[str, tuple[str, int, Path]], dest: Path) -> list[Path]:
    return [ship_run(run_dir, dest) for _, _, run_dir in best.values()]


def run_full(
    config: str | Path = PROFILE_CONFIG,
    runs_dir: str | Path = "runs/full",
    curves_out: str | Path = "results/learning_curves",
    pretrained_dir: str | Path = PRETRAINED_DIR,
    quick: bool = False,
    reuse: bool = False,
    backend=None,
) -> dict:
    """Train, draw the learning curves and ship the best agents (see the module docstring).

    Returns:
        ``{"best": {env id: (algo, seed, run dir)}, "durations": {run: s}, "train_time": s,
        "files": [...]}``.
    """
    cfg = load_profile_config(config, quick)
    trainer = _Trainer(cfg, Path(runs_dir), reuse, backend)
    seeds = cfg["seeds"]
    start = time.perf_counter()
    fixed_jobs = [
        trainer.job(e["algo"], e["env_id"], s, e["timesteps"]) for e in cfg["fixed"] for s in seeds
    ]
    fixed = trainer.run(fixed_jobs, "training profile: fixed task")
    best = {e["env_id"]: _best(fixed, e["env_id"]) for e in cfg["fixed"]}
    random_jobs = [
        trainer.job(e.get("algo") or best[e["like"]][0], e["env_id"], s, e["timesteps"])
        for e in cfg["randomized"]
        for s in seeds
    ]
    randomized = trainer.run(random_jobs, "training profile: task families")
    train_time = time.perf_counter() - start
    best |= {e["env_id"]: _best(randomized, e["env_id"]) for e in cfg["randomized"]}
    groups: dict[str, dict] = {"fixed-task": fixed, "randomized": {}, "dexterous": {}}
    for key, seeds_runs in randomized.items():
        family = gym.spec(key[1]).kwargs.get("task_family")
        groups["dexterous" if family == "dexterous" else "randomized"][key] = seeds_runs
    refs = {
        name: _references(next(iter(next(iter(g.values())).values())))
        for name, g in groups.items()
        if g
    }
    files = _write_curves(
        cfg, fixed | randomized, groups, refs, best, trainer.durations, train_time, Path(curves_out)
    )
    files += _ship(best, Path(pretrained_dir))
    return {
        "best": best,
        "durations": trainer.durations,
        "train_time": train_time,
        "files": files,
        "pretrained_dir": str(pretrained_dir),
    }
