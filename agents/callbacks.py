"""Training callbacks: raw-cost evaluation and training-episode statistics.

The progress bar is SB3's own (``learn(progress_bar=True)``, tqdm + rich).
:class:`RawCostEvalCallback` replaces ``EvalCallback`` / ``MaskableEvalCallback``: it evaluates
with the project's harness, :mod:`wag_gym.evaluation.harness` (masked ``predict`` for
MaskablePPO, deterministic, on held-out tasks) and records what the benchmark reports, the raw
executed torque cost and the success rate from ``info``, never the (possibly normalised) reward
the learner sees.
"""

from __future__ import annotations

import csv
import math
import time
from collections import deque
from collections.abc import Sequence
from pathlib import Path

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from agents.envs import eval_summary, evaluate_model

__all__ = ["RawCostEvalCallback", "EpisodeCostCallback", "EVAL_COLUMNS"]

#: Columns of ``evaluations.csv``.
EVAL_COLUMNS = ("timesteps", "wall_time_s", "mean_cost", "success_rate", "mean_reward")


class RawCostEvalCallback(BaseCallback):
    """Evaluate every ``eval_freq`` calls (and at the end) and append a row to a CSV.

    Each row (:data:`EVAL_COLUMNS`): the model's ``num_timesteps``, the wall time since training
    started, the mean raw executed torque cost of the successful episodes (NaN without any), the
    success rate and the mean raw episode reward. The same numbers go to the SB3 logger under
    ``eval/``. The model with the best ``(success rate, -mean cost)`` so far is saved as
    ``best_model.zip`` next to the CSV.

    Args:
        eval_env: The evaluation environment (`agents.envs.make_eval_env`).
        task_seeds: The evaluation tasks (`agents.envs.eval_task_seeds`).
        eval_freq: Evaluate every ``eval_freq`` callback calls (``env steps / n_envs``).
        csv_path: The CSV (appended to when it exists).
        deterministic: Deterministic actions.
    """

    def __init__(
        self,
        eval_env: gym.Env,
        task_seeds: Sequence[int | None],
        eval_freq: int,
        csv_path: str | Path,
        deterministic: bool = True,
    ) -> None:
        super().__init__()
        self.eval_env = eval_env
        self.task_seeds = list(task_seeds)
        self.eval_freq = int(eval_freq)
        self.csv_path = Path(csv_path)
        self.deterministic = deterministic
        self.reward_scale = float(eval_env.unwrapped.reward_scale)
        self.best: tuple[float, float] = (-math.inf, -math.inf)
        self.last: dict[str, float] = {}
        self._t0 = 0.0
        self._last_step = -1

    def _on_training_start(self) -> None:
        self._t0 = time.perf_counter()
        self.csv_path.parent.mkdir(parents=True, exist_ok=True)
        if not self.csv_path.is_file():
            with self.csv_path.open("w", newline="") as fh:
                csv.writer(fh).writerow(EVAL_COLUMNS)

    def _on_step(self) -> bool:
        if self.n_calls % self.eval_freq == 0:
            self.evaluate_now()
        return True

    def _on_training_end(self) -> None:
        if self._last_step != self.num_timesteps:
            self.evaluate_now()

    def evaluate_now(self) -> dict[str, float]:
        """Evaluate the current model, write the row, log it and keep the best model."""
        records = evaluate_model(self.model, self.eval_env, self.task_seeds, self.deterministic)
        row = {
            "timesteps": int(self.num_timesteps),
            "wall_time_s": time.perf_counter() - self._t0,
            **eval_summary(records, self.reward_scale),
        }
        with self.csv_path.open("a", newline="") as fh:
            csv.writer(fh).writerow([_cell(row[c]) for c in EVAL_COLUMNS])
        for key in ("mean_cost", "success_rate", "mean_reward"):
            if not math.isnan(row[key]):
                self.logger.record(f"eval/{key}", row[key])
        score = (row["success_rate"], -row["mean_cost"] if row["success_rate"] > 0 else -math.inf)
        if score > self.best:
            self.best = score
            self.model.save(self.csv_path.with_name("best_model.zip"))
        self.last = row
        self._last_step = self.num_timesteps
        return row


def _cell(value: float | int) -> str:
    return str(value) if isinstance(value, int) else f"{value:.6g}"


class EpisodeCostCallback(BaseCallback):
    """Log the raw cost and success of the training episodes (``info``, not the reward).

    At each rollout end: ``rollout/success_cost_mean``, the mean executed raw torque cost (sum of
    ``info["cost"]``) of the last ``window`` successful training episodes. (SB3 itself logs
    ``rollout/success_rate`` from ``info["is_success"]``.)
    """

    def __init__(self, window: int = 100) -> None:
        super().__init__()
        self.costs: deque[float] = deque(maxlen=window)
        self._running: np.ndarray | None = None

    def _on_step(self) -> bool:
        infos, dones = self.locals["infos"], self.locals["dones"]
        if self._running is None:
            self._running = np.zeros(len(infos))
        for i, (info, done) in enumerate(zip(infos, dones)):
            self._running[i] += float(info.get("cost", 0.0))
            if done:
                if info.get("is_success"):
                    self.costs.append(self._running[i])
                self._running[i] = 0.0
        return True

    def _on_rollout_end(self) -> None:
        if self.costs:
            self.logger.record("rollout/success_cost_mean", float(np.mean(self.costs)))
