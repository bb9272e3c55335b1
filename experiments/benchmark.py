"""The benchmark (the main job): every baseline and the shipped agents through one harness.

    python -m experiments.benchmark [--config CONFIG] [--out results/benchmark] [--quick]
        [--resume] [--ray [--workers N] | --ray-address ADDR]
    python -m experiments.benchmark --full [--profile-config CONFIG] [--runs runs/full]
        [--curves-out results/learning_curves] [--pretrained-dir DIR] [--reuse] [--quick]

Runs every entry of the config (``experiments/configs/benchmark.yaml``: the baselines of
:mod:`baselines.policies` and the pretrained agents of ``agents/pretrained/``, kind ``agent``)
through :func:`wag_gym.evaluation.harness.evaluate` on the default task and the seeded task
set, executed in PyBullet, and writes into ``--out``:

* ``records.csv``: one row per episode (:class:`~wag_gym.evaluation.harness.EpisodeRecord`);
* ``summary.json``: per policy and task set the numbers of
  :func:`~wag_gym.evaluation.harness.summarize` plus the cost ratio to the reference policy, and
  the run's metadata;
* ``table.md`` / ``table.csv``: the table (success rate, executed torque cost mean and sample
  std over the successful episodes, planned cost, cost ratio to the reference on the tasks both
  solve, decision wall time per task, inverse-problem evaluations), with a header naming the
  machine, the date, the config and the total run time; with the config's ``versus`` (policy
  names), also each policy's cost against each of them on the episodes both solve, and its
  decision time against theirs (:func:`versus_rows`);
* ``figures/``: for the default task, the transition graph (fig. 10), snapshots (fig. 11) and the
  torques / forces / slip velocities of the configured planner run with its ``trajectory.csv``,
  and the same figures of every agent's mode sequence.

``--full`` first retrains every agent on several seeds (:mod:`experiments.training_profile`:
learning curves into ``--curves-out``, the best agent of each variant copied into
``--pretrained-dir``), then runs the benchmark on the agents it trained. ``--quick`` applies the
configs' ``quick`` overlays (two tasks, one seed per policy, tiny budgets) for the tests. Bad
arguments print one line and exit with status 2.

A config may also give ``env_seeds`` (one episode per task and seed, ``reset(seed=s)``: the
model-plant draws of a ``mismatch`` env; with ``env_seed_stride`` each task its own seeds,
:func:`~wag_gym.evaluation.harness.evaluate`) and, per policy entry, ``env_kwargs`` merged over the
config's (e.g. ``{feedback: closed}`` for a closed-loop row beside the open-loop ones).
:func:`normalize_config` and :func:`evaluate_entries` are the pieces other pipelines reuse
(:mod:`experiments.closed_loop`).

Every episode is one unit of :func:`experiments.sweep.run_units` (its policy, policy seed, task
and env seed travel with it, and a fresh env runs it): in process by default, as Ray tasks with
``--ray`` (a local instance, ``--workers`` CPUs) or ``--ray-address`` (a cluster), with the same
records either way. Each episode's record is appended to ``OUT/units.jsonl`` as it finishes;
``--resume`` keeps those whose unit is unchanged. An episode that raises is left out of the
table and named in its header; the others run.
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import sys
import time
from pathlib import Path

from baselines.search import SEARCH_ORDERS
from experiments import CONFIG_DIR
from experiments.sweep import add_backend_arguments, backend_from_args
from wag_gym.cli import ArgumentParser

__all__ = [
    "DEFAULT_CONFIG",
    "GUIDED_OPTIONS",
    "TABLE_COLUMNS",
    "CONFIG_KEYS",
    "load_benchmark_config",
    "normalize_config",
    "evaluate_entries",
    "episode_units",
    "run_episode",
    "sweep_text",
    "summary_table",
    "versus_rows",
    "versus_markdown",
    "describe_entry",
    "agent_runs",
    "run",
    "main",
]

DEFAULT_CONFIG = CONFIG_DIR / "benchmark.yaml"

#: Options of an ``agent`` entry beside its ``lookahead``: the keyword arguments of
#: :class:`baselines.policies.GuidedPolicy` (``top_k``, ``improve``, ``fallback`` and
#: ``zero_decision`` integers, ``order`` a name of :data:`baselines.search.SEARCH_ORDERS`, the
#: others true or false).
GUIDED_OPTIONS = (
    "rehearse",
    "top_k",
    "replan",
    "first_found",
    "improve",
    "order",
    "fallback",
    "zero_decision",
)
#: The integer options of :data:`GUIDED_OPTIONS` and their least values.
_GUIDED_COUNTS = {"top_k": 1, "improve": 0, "fallback": 1, "zero_decision": 1}
#: The options of :data:`GUIDED_OPTIONS` that name one of a few choices.
_GUIDED_CHOICES = {"order": SEARCH_ORDERS}

#: Keys of a benchmark config.
CONFIG_KEYS = (
    "env",
    "physics",
    "env_kwargs",
    "task_seeds",
    "policies",
    "reference",
    "figures",
    "max_seeds",
    "kind_params",
    "env_seeds",
    "env_seed_stride",
    "versus",
)

#: Columns of ``table.csv``.
TABLE_COLUMNS = (
    "policy",
    "task_set",
    "episodes",
    "success_rate",
    "cost_mean",
    "cost_std",
    "planned_cost_mean",
    "cost_ratio_to_reference",
    "planned_ratio_to_reference",
    "ratio_n",
    "wall_time_mean",
    "evaluations_mean",
)


def _seeds_spec(spec, where: str) -> list[int]:
    from wag_gym.evaluation.config import UsageError

    if spec in ("held_out", "train"):  # a split of the dexterous tier
        from wag_gym.envs.task_family import dexterous_split

        return list(dexterous_split(spec))
    if isinstance(spec, dict):
        unknown = set(spec) - {"start", "stop"}
        if unknown or "stop" not in spec:
            raise UsageError(f"{where} mapping needs 'stop' (and optional 'start'), got {spec!r}")
        return list(range(int(spec.get("start", 0)), int(spec["stop"])))
    if isinstance(spec, list) and all(
        isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in spec
    ):
        return list(spec)
    raise UsageError(
        f"{where} must be a list of integers >= 0, {{start, stop}}, or a split of the dexterous "
        f"tier ('held_out' or 'train'), got {spec!r}"
    )


def _family(env_id: str) -> str:
    """What a task seed names on ``env_id``: ``"tier"`` (the dexterous tier) or ``"random"``."""
    import gymnasium as gym

    import wag_gym  # noqa: F401  (registers the ids)

    try:
        family = gym.spec(env_id).kwargs.get("task_family", "default")
    except gym.error.Error:  # an unknown id: the harness names it when it runs
        family = "default"
    return "tier" if family == "dexterous" else "random"


def load_benchmark_config(
    path: str | Path = DEFAULT_CONFIG, quick: bool = False, pretrained_dir: str | Path | None = None
) -> dict:
    """Read and validate a benchmark config.

    Args:
        path: The YAML file (see ``experiments/configs/benchmark.yaml``).
        quick: Apply its ``quick`` overlay.
        pretrained_dir: Where the ``agent`` entries' ``pretrained`` ids live (default the
            shipped ``agents/pretrained``).

    Returns:
        The config with ``task_seeds`` expanded to a list and every policy entry normalised to
        ``{name, kind, params, seeds, env_kwargs}`` (``seeds`` None for a single run;
        ``kind_params`` and ``max_seeds`` applied; an agent's ``params`` resolved to
        ``{"run": DIR}``).

    Raises:
        UsageError: for a missing file, unknown keys or kinds, or malformed entries.
    """
    from wag_gym.evaluation.config import load_config

    cfg = load_config(path, CONFIG_KEYS, quick)
    return normalize_config(cfg, f"config {cfg['path']!r}", pretrained_dir)


def normalize_config(cfg: dict, where: str, pretrained_dir: str | Path | None = None) -> dict:
    """Validate and normalise a benchmark config mapping (see :func:`load_benchmark_config`).

    Args:
        cfg: The mapping (keys :data:`CONFIG_KEYS`; ``path`` and ``quick`` are kept).
        where: How errors name it (``"config 'x.yaml'"``, or a section of another config).
        pretrained_dir: Where the ``agent`` entries' ``pretrained`` ids live.

    Returns:
        The normalised config (``task_seeds`` a list, ``env_seeds`` a list or None, entries
        ``{name, kind, params, seeds, env_kwargs}``).

    Raises:
        UsageError: for unknown keys or kinds, or malformed entries.
    """
    from baselines.policies import POLICY_KINDS
    from wag_gym.evaluation.config import UsageError

    cfg = dict(cfg)
    unknown = set(cfg) - set(CONFIG_KEYS) - {"path", "quick"}
    if unknown:
        raise UsageError(f"{where}: unknown keys {sorted(unknown)}")
    cfg.setdefault("quick", False)
    spec = cfg.get("task_seeds", [])
    cfg["task_seeds"] = _seeds_spec(spec, f"{where}: task_seeds")
    cfg.setdefault("env", "WholeArmGrasp-v0")
    kind = f"{spec} tier tasks" if isinstance(spec, str) else f"{_family(cfg['env'])} tasks"
    cfg["task_set"] = f"{len(cfg['task_seeds'])} {kind}"
    cfg.setdefault("physics", "pybullet")
    cfg["env_kwargs"] = cfg.get("env_kwargs") or {}
    if not isinstance(cfg["env_kwargs"], dict):
        raise UsageError(f"{where}: env_kwargs must be a mapping, got {cfg['env_kwargs']!r}")
    env_seeds = cfg.get("env_seeds")
    cfg["env_seeds"] = None if env_seeds is None else _seeds_spec(env_seeds, f"{where}: env_seeds")
    stride = cfg.get("env_seed_stride")
    if stride is not None and (
        cfg["env_seeds"] is None
        or isinstance(stride, bool)
        or not isinstance(stride, int)
        or stride < 1
    ):
        raise UsageError(f"{where}: env_seed_stride must be an integer >= 1 with env_seeds")
    cfg["env_seed_stride"] = stride
    kind_params = cfg.get("kind_params") or {}
    max_seeds = cfg.get("max_seeds")
    kinds = {*POLICY_KINDS, "agent"}
    entries, names = [], set()
    for e in cfg.get("policies") or []:
        if not isinstance(e, dict) or "kind" not in e:
            raise UsageError(f"{where}: a policy entry needs a 'kind', got {e!r}")
        bad = set(e) - {"name", "kind", "params", "seeds", "env_kwargs"}
        if bad:
            raise UsageError(f"{where}: policy entry {e!r}: unknown keys {sorted(bad)}")
        if e["kind"] not in kinds:
            raise UsageError(
                f"{where}: unknown policy kind {e['kind']!r}: expected {sorted(kinds)}"
            )
        name = str(e.get("name", e["kind"]))
        if name in names:
            raise UsageError(f"{where}: policy name {name!r} is used twice")
        names.add(name)
        seeds = e.get("seeds")
        if seeds is not None:
            seeds = _seeds_spec(seeds, f"{where}: seeds of {name!r}")
            seeds = seeds[: int(max_seeds)] if max_seeds is not None else seeds
        params = {**(e.get("params") or {}), **(kind_params.get(e["kind"]) or {})}
        if e["kind"] == "agent":
            lookahead = params.pop("lookahead", None)
            options = {key: params.pop(key) for key in GUIDED_OPTIONS if key in params}
            critic = params.pop("critic", None)
            runs = _parse_agent_runs(params, pretrained_dir, where)
            params = {"run": str(runs[0]) if len(runs) == 1 else [str(r) for r in runs]}
            if critic is not None:
                if not isinstance(critic, str):
                    raise UsageError(
                        f"{where}: critic of {name!r} must be a critic's directory (the output "
                        f"of python -m experiments.segment_critic), got {critic!r}"
                    )
                params["critic"] = critic
            if lookahead is not None:
                if isinstance(lookahead, bool) or not isinstance(lookahead, int) or lookahead < 1:
                    raise UsageError(
                        f"{where}: lookahead of {name!r} must be an integer >= 1 (model "
                        f"segments), got {lookahead!r}"
                    )
                params["lookahead"] = lookahead
            for key, value in options.items():
                if lookahead is None:
                    raise UsageError(f"{where}: {key} of {name!r} needs a lookahead")
                choices = _GUIDED_CHOICES.get(key)
                if choices is not None and value not in choices:
                    raise UsageError(
                        f"{where}: {key} of {name!r} must be one of {', '.join(choices)}, got "
                        f"{value!r}"
                    )
                least = _GUIDED_COUNTS.get(key)
                if least is not None and (
                    isinstance(value, bool) or not isinstance(value, int) or value < least
                ):
                    raise UsageError(
                        f"{where}: {key} of {name!r} must be an integer >= {least}, got {value!r}"
                    )
                if least is None and choices is None and not isinstance(value, bool):
                    raise UsageError(
                        f"{where}: {key} of {name!r} must be true or false, got {value!r}"
                    )
                params[key] = value
            if params.get("rehearse") and params.get("replan"):
                raise UsageError(f"{where}: {name!r} cannot both rehearse and replan")
            if "improve" in params and params.get("first_found", True):
                raise UsageError(
                    f"{where}: improve of {name!r} bounds a branch and bound: it needs "
                    "first_found: false"
                )
        env_kwargs = e.get("env_kwargs") or {}
        if not isinstance(env_kwargs, dict):
            raise UsageError(f"{where}: env_kwargs of {name!r} must be a mapping")
        entries.append(
            {
                "name": name,
                "kind": e["kind"],
                "params": params,
                "seeds": seeds,
                "env_kwargs": env_kwargs,
            }
        )
    if not entries:
        raise UsageError(f"{where} lists no policies")
    cfg["policies"] = entries
    if cfg.get("reference") is not None and cfg["reference"] not in names:
        raise UsageError(f"{where}: reference {cfg['reference']!r} is not a policy name")
    versus = cfg.get("versus") or []
    if not isinstance(versus, list) or any(v not in names for v in versus):
        raise UsageError(f"{where}: versus must be a list of policy names, got {versus!r}")
    cfg["versus"] = versus
    cfg["figures"] = cfg.get("figures") or {"planner": {"it_max": 2, "seed": 0}}
    return cfg


def _parse_agent_runs(params: dict, pretrained_dir, where: str) -> list[Path]:
    """The run directories of an ``agent`` entry: ``{pretrained: ENV_ID}``, ``{run: DIR}`` or
    ``{run: [DIR, DIR, ...]}`` (an ensemble, :class:`~wag_gym.evaluation.sb3.AgentEnsemble`),
    its optional ``lookahead`` and :data:`GUIDED_OPTIONS` taken off."""
    from agents import PRETRAINED_DIR
    from wag_gym.evaluation.config import UsageError

    if set(params) == {"pretrained"}:
        return [Path(pretrained_dir or PRETRAINED_DIR) / str(params["pretrained"])]
    if set(params) == {"run"}:
        run = params["run"]
        if isinstance(run, list):
            if len(run) < 2 or not all(isinstance(r, str) for r in run):
                raise UsageError(
                    f"{where}: an ensemble's run must list two or more run directories, got {run!r}"
                )
            return [Path(r) for r in run]
        return [Path(run)]
    raise UsageError(
        f"{where}: an agent entry takes params {{pretrained: ID}}, {{run: DIR}} or {{run: [DIR, "
        f"...]}} (an ensemble), and optionally critic: DIR, lookahead: N and "
        f"{', '.join(GUIDED_OPTIONS)}; got "
        f"{sorted(params)}"
    )


def agent_runs(entry: dict) -> list[Path]:
    """The run directories of a normalised ``agent`` entry (two or more for an ensemble)."""
    run = entry["params"]["run"]
    return [Path(r) for r in run] if isinstance(run, list) else [Path(run)]


def _policy(entry: dict, seed: int | None):
    """A fresh policy of a config entry, with ``seed`` (None: the entry has no seeds)."""
    from baselines.policies import GuidedPolicy, make_policy
    from wag_gym.evaluation.sb3 import load_agent, load_ensemble

    if entry["kind"] == "agent":
        runs = agent_runs(entry)
        if len(runs) == 1:
            agent = load_agent(runs[0], name=entry["name"])
        else:
            agent = load_ensemble(runs, name=entry["name"])
        if "critic" in entry["params"]:
            from agents.critic import CriticFilter, load_critic

            agent = CriticFilter(agent, load_critic(entry["params"]["critic"]), name=entry["name"])
        if "lookahead" not in entry["params"]:
            return agent
        options = {key: entry["params"][key] for key in GUIDED_OPTIONS if key in entry["params"]}
        guided = GuidedPolicy(agent, max_evaluations=entry["params"]["lookahead"], **options)
        guided.name = entry["name"]
        return guided
    params = dict(entry["params"])
    if seed is not None:
        params["seed"] = seed
    return make_policy(entry["kind"], name=entry["name"], **params)


def run_episode(spec: dict) -> dict:
    """One unit of the benchmark: one policy on one task (and env seed) through the harness.

    Args:
        spec: ``{entry, policy_seed, env, physics, env_kwargs, task_seed, env_seed,
            env_seed_stride}`` (:func:`episode_units`); an agent entry also carries its
            ``model_sha256``, so that a retrained agent is a different unit.

    Returns:
        The episode's :class:`~wag_gym.evaluation.harness.EpisodeRecord` as a dict.
    """
    from wag_gym.evaluation.harness import evaluate

    (record,) = evaluate(
        _policy(spec["entry"], spec["policy_seed"]),
        spec["env"],
        [spec["task_seed"]],
        physics=spec["physics"],
        env_kwargs=spec["env_kwargs"],
        env_seeds=None if spec["env_seed"] is None else [spec["env_seed"]],
        env_seed_stride=spec["env_seed_stride"],
    )
    return record.as_dict()


def episode_units(cfg: dict) -> list:
    """The benchmark's units (:class:`experiments.sweep.Unit`, one episode each) for ``cfg``.

    In the order of the records: entries, then policy seeds, tasks (the default task first)
    and env seeds. Each unit carries its policy seed, task seed and env seed: none depends on
    another's episode.
    """
    from experiments.provenance import file_sha256
    from experiments.sweep import Unit

    units = []
    for entry in cfg["policies"]:
        extra = {}
        if entry["kind"] == "agent":
            shas = []
            for run in agent_runs(entry):
                model = run / "model.zip"
                shas.append(file_sha256(model) if model.is_file() else "")
            extra["model_sha256"] = shas[0] if len(shas) == 1 else shas
            if "critic" in entry["params"]:
                from agents.critic import WEIGHTS

                weights = Path(entry["params"]["critic"]) / WEIGHTS
                extra["critic_sha256"] = file_sha256(weights) if weights.is_file() else ""
        for seed in entry["seeds"] if entry["seeds"] is not None else [None]:
            for task in [None, *cfg["task_seeds"]]:
                for env_seed in cfg["env_seeds"] or [None]:
                    spec = {
                        "entry": entry,
                        "policy_seed": seed,
                        "env": cfg["env"],
                        "physics": cfg["physics"],
                        "env_kwargs": {**cfg["env_kwargs"], **entry["env_kwargs"]},
                        "task_seed": task,
                        "env_seed": env_seed,
                        "env_seed_stride": cfg["env_seed_stride"],
                        **extra,
                    }
                    key = (
                        f"{entry['name']}|seed={seed}|task={'default' if task is None else task}"
                        f"|env_seed={env_seed}"
                    )
                    units.append(Unit(key, run_episode, (spec,)))
    return units


def interleaved(units: list) -> list:
    """``units`` (of :func:`episode_units`) in the order they are dispatched: each entry's
    first episode, then each one's second, and so on (an entry with fewer episodes drops out).

    Every entry's episodes then run over the same stretch of the sweep, so a drift of the
    machine's speed during it (or another load) shifts every entry's decision times alike,
    instead of weighing on the entries that run last; their ratios (``versus_rows``) compare
    like with like.
    """
    per_entry: dict[str, list] = {}
    for unit in units:
        per_entry.setdefault(unit.args[0]["entry"]["name"], []).append(unit)
    rounds = itertools.zip_longest(*per_entry.values())
    return [unit for round_ in rounds for unit in round_ if unit is not None]


def evaluate_entries(
    cfg: dict, backend=None, store=None, desc: str = "benchmark", progress: bool = True
) -> tuple[dict[str, list], object]:
    """Run every policy entry of a normalised config through the harness, one unit per episode.

    Each entry runs on ``cfg["env"]`` with the config's ``env_kwargs`` and the entry's over
    them, on the default task and ``cfg["task_seeds"]``, once per ``cfg["env_seeds"]`` when
    given, once per policy seed: the units of :func:`episode_units`, run by
    :func:`experiments.sweep.run_units` in process or on Ray. An episode that raised is left out
    of the records and named in the report.

    Args:
        cfg: A config of :func:`normalize_config`.
        backend: :class:`experiments.sweep.Backend` (default in process).
        store: :class:`experiments.sweep.UnitStore` to resume from and write to (None: none).
        desc: The progress bar's label.
        progress: Show the progress bar.

    Returns:
        ``(records, report)``: the :class:`~wag_gym.evaluation.harness.EpisodeRecord` lists by
        entry name, and the :class:`experiments.sweep.SweepReport`.
    """
    from experiments.sweep import Backend, SweepReport, run_units
    from wag_gym.evaluation.harness import EpisodeRecord

    backend = backend or Backend()
    units = episode_units(cfg)
    run = run_units(interleaved(units), backend, store, desc=desc, progress=progress)
    by_key = {o.key: o for o in run}
    outcomes = [by_key[u.key] for u in units]
    records: dict[str, list] = {e["name"]: [] for e in cfg["policies"]}
    for unit, outcome in zip(units, outcomes):
        if outcome.ok:
            records[unit.args[0]["entry"]["name"]].append(EpisodeRecord(**outcome.result))
    return records, SweepReport.of(outcomes, backend)


def _ratios(records, ref: dict, field: str) -> list[float]:
    out = []
    for r in records:
        base = ref.get(r.task)
        if r.success and base is not None and getattr(base, field) > 0:
            out.append(getattr(r, field) / getattr(base, field))
    return out


def versus_rows(cfg: dict, records: dict) -> dict:
    """Each policy's cost against each ``versus`` policy's on the task-set episodes both solve.

    A pair is an episode of the policy and one of the other's on the same task and env seed, both
    successful (the other's policy seeds each make a pair).

    Beside the costs, the decision times: each policy's mean decision time over its task-set
    episodes (every one, solved or not: both run the same episodes) and how many times the
    other's exceeds it (``speedup``; None for a policy that took no measurable time).

    Returns:
        ``{other: {name: {pairs, cost, other_cost, ratio, decision, other_decision,
        speedup}}}``: the mean executed costs over the pairs and their ratio (None without a
        pair), and the mean decision times [s] and their ratio.
    """
    import numpy as np

    out: dict = {}
    for other in cfg["versus"]:
        theirs: dict = {}
        for r in records[other]:
            if r.task_seed is not None and r.success:
                theirs.setdefault((r.task, r.env_seed), []).append(r.cost)
        their_time = _task_set_decision_time(records[other])
        rows = {}
        for entry in cfg["policies"]:
            if entry["name"] == other:
                continue
            pairs = np.array([(r.cost, c) for r in records[entry["name"]]
                              if r.task_seed is not None and r.success
                              for c in theirs.get((r.task, r.env_seed), [])])  # fmt: skip
            row = {"pairs": len(pairs), "cost": None, "other_cost": None, "ratio": None}
            if len(pairs):
                mine, their = pairs.mean(axis=0)
                row.update(cost=float(mine), other_cost=float(their), ratio=float(mine / their))
            my_time = _task_set_decision_time(records[entry["name"]])
            speedup = None
            if my_time and their_time is not None:
                speedup = their_time / my_time
            row.update(decision=my_time, other_decision=their_time, speedup=speedup)
            rows[entry["name"]] = row
        out[other] = rows
    return out


def _task_set_decision_time(records) -> float | None:
    """The mean decision time [s] over the task-set episodes of ``records`` (None without)."""
    times = [r.decision_time for r in records if r.task_seed is not None]
    return float(sum(times) / len(times)) if times else None


def versus_markdown(versus: dict, task_set: str) -> list[str]:
    """The lines of :func:`versus_rows`' tables (none without ``versus``)."""
    lines: list[str] = []
    for other, against in versus.items():
        lines += [
            "",
            f"Against `{other}` on the {task_set} episodes both solve (pairs: an episode of the "
            f"policy and one of `{other}`'s on the same task and env seed, each of its seeds a "
            "pair): the mean executed cost of each over the pairs, and their ratio; the mean "
            f"decision time of each over its {task_set} episodes (every one), and how many "
            f"times `{other}`'s exceeds the policy's.",
            "",
            f"| policy | pairs | cost | `{other}`'s cost | ratio | decision [s] | "
            f"`{other}`'s decision [s] | times faster |",
            "|---|---|---|---|---|---|---|---|",
        ]
        lines += [
            f"| {name} | {v['pairs']} | {_fmt(v['cost'])} | {_fmt(v['other_cost'])} | "
            f"{_fmt(v['ratio'], '.3f')} | {_fmt(v['decision'], '.3f')} | "
            f"{_fmt(v['other_decision'], '.3f')} | {_fmt(v['speedup'], '.1f')} |"
            for name, v in against.items()
        ]
    return lines


def _fmt(v, spec: str = ".2f") -> str:
    return "-" if v is None else format(v, spec)


def _figures(cfg: dict, out: Path) -> list[str]:
    """Figures (a)-(c) on the default task: the configured planner run (with its trajectory.csv),
    then the mode sequence of every ``agent`` entry, drawn the same way."""
    from baselines.policies import PlannerPolicy
    from experiments.figures import episode_figures
    from wag_gym.evaluation.harness import evaluate

    p = cfg["figures"]["planner"]
    planner = PlannerPolicy(it_max=int(p["it_max"]), seed=int(p["seed"]))
    runs = [(planner, f"planner it_max = {planner.it_max}, seed {planner.seed}", "_default")]
    for e in cfg["policies"]:
        if e["kind"] == "agent":
            runs.append((_policy(e, None), e["name"], f"_{e['name']}"))
    written: list[str] = []
    for policy, what, suffix in runs:

        def draw(env, record, policy=policy, what=what, suffix=suffix) -> None:
            label = (
                f"default task, {what}; executed cost {record.cost:.2f}, success {record.success}"
            )
            planner_run = isinstance(policy, PlannerPolicy)
            # the paper's planner draws its transition graph; a plan on the env's decisions
            # (an env with further decisions) is drawn as the episode executed it
            result = policy.result if planner_run and hasattr(policy.result, "graph") else None
            files = episode_figures(
                env, result, out / "figures", label, suffix=suffix, trajectory=planner_run
            )
            written.extend(str(f) for f in files)

        evaluate(
            policy,
            cfg["env"],
            None,
            physics=cfg["physics"],
            env_kwargs=cfg["env_kwargs"],
            on_episode=draw,
        )
    return written


def summary_table(cfg: dict, records: dict) -> tuple[list[dict], dict]:
    """The table's rows (:data:`TABLE_COLUMNS`) and the summaries by entry and task set.

    Args:
        cfg: A config of :func:`normalize_config`.
        records: The records by entry name (:func:`evaluate_entries`).

    Returns:
        ``(rows, summary)``: ``summary[name][task_set]`` is
        :func:`~wag_gym.evaluation.harness.summarize` of the records plus the cost ratios to
        the reference, the entry's kind, params and seeds.
    """
    import numpy as np

    from wag_gym.evaluation.harness import summarize

    ref_name = cfg.get("reference")
    ref = {r.task: r for r in records[ref_name] if r.success} if ref_name else {}
    rows, summary = [], {}
    random_set = cfg["task_set"]
    for entry in cfg["policies"]:
        name = entry["name"]
        summary[name] = {}
        for task_set, recs in (
            ("default", [r for r in records[name] if r.task_seed is None]),
            (random_set, [r for r in records[name] if r.task_seed is not None]),
        ):
            if not recs:
                continue
            s = summarize(recs)
            cr = _ratios(recs, ref, "cost")
            pr = _ratios(recs, ref, "planned_cost")
            s["cost_ratio_to_reference"] = float(np.mean(cr)) if cr else None
            s["planned_ratio_to_reference"] = float(np.mean(pr)) if pr else None
            s["ratio_n"] = len(cr)
            s["kind"] = entry["kind"]
            s["params"] = entry["params"]
            s["seeds"] = entry["seeds"]
            summary[name][task_set] = s
            rows.append(
                {
                    "policy": name,
                    "task_set": task_set,
                    "episodes": s["n_episodes"],
                    **{k: s[k] for k in TABLE_COLUMNS[3:]},
                }
            )
    return rows, summary


def describe_entry(entry: dict) -> str:
    """What a policy entry is; for an agent: algorithm, training env id, seed and steps (or its
    imitation data); then the entry's own env arguments, if any."""
    from wag_gym.evaluation.sb3 import read_run_config

    if entry["kind"] == "agent":
        configs = [read_run_config(run) for run in agent_runs(entry)]
        c = configs[0]

        def how(run_config: dict) -> str:
            taught = run_config.get("imitation")
            if taught:
                return f"behaviour-cloned on {taught['decisions']} decisions (`{taught['config']}`)"
            return f"{run_config.get('num_timesteps', run_config.get('timesteps'))} steps"

        if len(configs) == 1:
            text = f"agent: {c['algo']} trained on {c['env_id']}, seed {c['seed']}, {how(c)}"
        else:
            seeds = ", ".join(str(x["seed"]) for x in configs)
            hows = "; ".join(dict.fromkeys(how(x) for x in configs))
            text = (
                f"ensemble of {len(configs)} agents (their mean probabilities): {c['algo']} "
                f"trained on {c['env_id']}, seeds {seeds}, {hows}"
            )
        if "critic" in entry["params"]:
            text += f", behind the critic `{entry['params']['critic']}` (the segments it expects "
            text += "the model to refuse last)"
        if "lookahead" in entry["params"]:
            text += f", with a lookahead of {entry['params']['lookahead']} model segments"
            text += " rehearsed in PyBullet" if entry["params"].get("rehearse") else ""
            if entry["params"].get("top_k") is not None:
                text += f", the agent's top {entry['params']['top_k']} actions per decision"
            if entry["params"].get("first_found") is False:
                text += ", the cheapest plan found within it (branch and bound)"
            if entry["params"].get("improve") is not None:
                text += f", at most {entry['params']['improve']} of them after the first plan"
            if entry["params"].get("order") == "discrepancy":
                text += ", walked by limited discrepancy search"
            if entry["params"].get("zero_decision") is not None:
                text += f", the zero-decision plan of {entry['params']['zero_decision']} segments "
                text += "first (the incumbent)"
            if entry["params"].get("fallback") is not None:
                text += f", without a plan a search of {entry['params']['fallback']} more from "
                text += "each other first mode"
            if entry["params"].get("replan"):
                text += ", searched again from the current state at every decision"
    else:
        text = entry["kind"] + (f" {entry['params']}" if entry["params"] else "")
        text += f", seeds {entry['seeds']}" if entry["seeds"] is not None else ""
    return text + (f", env {entry['env_kwargs']}" if entry.get("env_kwargs") else "")


def sweep_text(sweep: dict) -> str:
    """One line on how a sweep ran (:class:`experiments.sweep.SweepReport` as a dict)."""
    text = (
        f"episodes run {sweep['backend']}, {sweep['units']} units "
        f"({sweep['unit_wall_time']:.1f} s of unit time)"
    )
    if sweep["resumed"]:
        text += f", {sweep['resumed']} resumed from units.jsonl"
    if sweep["failed"]:
        text += f"; {sweep['failed']} raised and are left out of the table: " + "; ".join(
            f"{k} ({v})" for k, v in sweep["errors"].items()
        )
    return text


def _markdown(cfg: dict, rows: list[dict], meta: dict) -> str:
    m = meta["machine"]
    lines = [
        f"# Benchmark on {cfg['env']}",
        "",
        f"- date: {meta['date']}",
        f"- machine: {m['platform']}, {m['processor']}, {m['cpus']} CPU(s), Python {m['python']}, "
        f"numpy {m['numpy']}" + (f", commit {m['commit']}" if m["commit"] else ""),
        f"- config: `{meta['config']}` (sha256 {meta['config_sha256'][:12]})"
        + (" with the `quick` overlay" if cfg["quick"] else ""),
        f"- environment: `{cfg['env']}`, physics `{cfg['physics']}`; tasks: the default "
        f"(paper's) task and the env family's task seeds {cfg['task_seeds']} "
        f"({cfg['task_set']})"
        + (f", env seeds {cfg['env_seeds']} per task" if cfg["env_seeds"] else "")
        + (f" (task N: + {cfg['env_seed_stride']} (N + 1))" if cfg.get("env_seed_stride") else ""),
        f"- total run time: {meta['run_time']:.1f} s (policies {meta['policies_time']:.1f} s, "
        f"figures {meta['figures_time']:.1f} s); {sweep_text(meta['sweep'])}",
        "",
        "Cost: executed torque cost int tau^T tau dt (eq. 31) of the torques applied in "
        f"{cfg['physics']}, no failure penalty; mean and sample std over the successful episodes "
        "(episodes = tasks x policy seeds x env seeds). Planned: the model cost of the same "
        "segments. "
        f"Ratio: mean of cost / `{cfg.get('reference')}` cost over the episodes whose task both "
        "solved (n). Wall: decision time per task (policy reset + act: planning), the simulation "
        "excluded. Evaluations: inverse-problem solves (`solve_segment`) by the policy per task.",
        "",
        "| policy | task set | episodes | success | cost mean \u00b1 std | planned | ratio (n) | "
        "planned ratio | wall [s] | evaluations |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        cost = "-" if r["cost_mean"] is None else f"{r['cost_mean']:.2f} \u00b1 {r['cost_std']:.2f}"
        lines.append(
            f"| {r['policy']} | {r['task_set']} | {r['episodes']} | "
            f"{100 * r['success_rate']:.0f} % | {cost} | {_fmt(r['planned_cost_mean'])} | "
            f"{_fmt(r['cost_ratio_to_reference'], '.3f')} ({r['ratio_n']}) | "
            f"{_fmt(r['planned_ratio_to_reference'], '.3f')} | {r['wall_time_mean']:.3f} | "
            f"{_fmt(r['evaluations_mean'], '.0f')} |"
        )
    unsolved = sorted(
        set.intersection(*[set(t) for t in meta["unsolved"].values()]) if meta["unsolved"] else [],
        key=lambda t: (t != "default", int(t.split(":")[1]) if ":" in t else -1),
    )
    lines += versus_markdown(meta["versus"], cfg["task_set"])
    lines += [
        "",
        "Tasks no policy solved: " + (", ".join(unsolved) if unsolved else "none") + ".",
        "",
        "Policies:",
        "",
    ]
    lines += [f"- `{e['name']}`: {describe_entry(e)}" for e in cfg["policies"]]
    lines += [
        "",
        "Figures of the default task in `figures/`: `transition_graph_default.png` (fig. 10), "
        "`snapshots_default.png` (fig. 11), `forces_default.png` of the planner; the same "
        "`*_{name}.png` for every agent (its mode sequence as a one-path graph); per-episode "
        "records in `records.csv`.",
        "",
    ]
    return "\n".join(lines)


def run(
    config: str | Path = DEFAULT_CONFIG,
    out: str | Path = "results/benchmark",
    quick: bool = False,
    pretrained_dir: str | Path | None = None,
    physics: str | None = None,
    backend=None,
    resume: bool = False,
) -> dict:
    """Run every policy of ``config`` and write the results (see the module docstring).

    Args:
        config: The YAML config.
        out: Output directory.
        quick: Apply the config's ``quick`` overlay.
        pretrained_dir: Where the agents' ``pretrained`` ids live (default the shipped ones).
        physics: Overrides the config's ``physics`` (``"model"`` or ``"pybullet"``).
        backend: Where the episodes run (:class:`experiments.sweep.Backend`; default in
            process).
        resume: Keep the episodes of ``out/units.jsonl`` whose unit is unchanged (else it is
            started afresh).

    Returns:
        The summary written to ``summary.json``.
    """
    from experiments.provenance import file_sha256, machine_info, utc_now
    from experiments.sweep import Backend, UnitStore
    from wag_gym.cli import writable_dir
    from wag_gym.evaluation.harness import write_records_csv, write_summary_json

    start = time.perf_counter()
    backend = backend or Backend()
    cfg = load_benchmark_config(config, quick, pretrained_dir)
    if physics is not None:
        cfg["physics"] = physics
    out = writable_dir(out)
    records, sweep = evaluate_entries(cfg, backend, UnitStore(out / "units.jsonl").start(resume))
    policies_time = time.perf_counter() - start
    t0 = time.perf_counter()
    figures = _figures(cfg, out)
    figures_time = time.perf_counter() - t0
    write_records_csv([r for recs in records.values() for r in recs], out / "records.csv")
    rows, summary = summary_table(cfg, records)
    meta = {
        "date": utc_now(),
        "machine": machine_info(),
        "config": cfg["path"],
        "config_sha256": file_sha256(config),
        "quick": cfg["quick"],
        "run_time": time.perf_counter() - start,
        "policies_time": policies_time,
        "sweep": dataclasses.asdict(sweep),
        "figures_time": figures_time,
        "figures": figures,
        "task_seeds": cfg["task_seeds"],
        "physics": cfg["physics"],
        "env": cfg["env"],
        "unsolved": {
            name: sorted({r.task for r in recs} - {r.task for r in recs if r.success})
            for name, recs in records.items()
        },
        "versus": versus_rows(cfg, records),
    }
    with (out / "table.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=TABLE_COLUMNS)
        w.writeheader()
        w.writerows(rows)
    (out / "table.md").write_text(_markdown(cfg, rows, meta))
    result = {"meta": meta, "policies": summary}
    write_summary_json(result, out / "summary.json")
    return result


def parser() -> ArgumentParser:
    """The command line's parser (see the module docstring)."""
    p = ArgumentParser(
        prog="python -m experiments.benchmark",
        description="The benchmark: every baseline and the shipped agents through one harness, "
        "executed in PyBullet; writes table.md/table.csv, records.csv, summary.json and figures.",
    )
    p.add_argument("--config", default=str(DEFAULT_CONFIG), help="benchmark config (YAML)")
    p.add_argument("--out", default="results/benchmark", help="output directory")
    p.add_argument(
        "--quick", action="store_true", help="the configs' tiny 'quick' overlay (for the tests)"
    )
    p.add_argument("--full", action="store_true", help="retrain every agent on several seeds first")
    p.add_argument(
        "--profile-config", default=None, help="training profile config of --full (YAML)"
    )
    p.add_argument("--runs", default="runs/full", help="--full: directory of the training runs")
    p.add_argument(
        "--curves-out",
        default="results/learning_curves",
        help="--full: output directory of the learning curves",
    )
    p.add_argument(
        "--pretrained-dir",
        default=None,
        help="directory of the agents the benchmark evaluates (default: the shipped "
        "agents/pretrained); --full writes the best agents there",
    )
    p.add_argument(
        "--reuse", action="store_true", help="--full: keep runs whose model.zip already exists"
    )
    p.add_argument(
        "--physics",
        choices=("pybullet", "model"),
        default=None,
        help="run the episodes in this physics instead of the config's (the plans stay the "
        "model's; 'model' measures what the plans reach before execution)",
    )
    add_backend_arguments(p, store="OUT/units.jsonl")
    return p


def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring); returns the exit status."""
    from wag_gym.cli import report

    try:
        args = parser().parse_args(argv)
        backend = backend_from_args(args)
        pretrained = args.pretrained_dir
        if args.full:
            from experiments import training_profile

            res = training_profile.run_full(
                args.profile_config or training_profile.PROFILE_CONFIG,
                args.runs,
                args.curves_out,
                pretrained or training_profile.default_pretrained_dir(),
                quick=args.quick,
                reuse=args.reuse,
                backend=backend,
            )
            print(
                f"training profile: {len(res['durations'])} runs in {res['train_time']:.0f} s; "
                f"curves in {args.curves_out}; agents in {res['pretrained_dir']}"
            )
            pretrained = res["pretrained_dir"]
        res = run(
            args.config,
            args.out,
            args.quick,
            pretrained,
            physics=args.physics,
            backend=backend,
            resume=args.resume,
        )
    except ValueError as exc:  # UsageError and the checks of the configs' values
        return report(exc)
    print(f"wrote {args.out}/table.md ({res['meta']['run_time']:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
