"""Stable-Baselines3 / sb3-contrib agents for the WholeArmGrasp environments.

* :mod:`agents.train` - the training script (``python -m agents.train --algo ppo ...``);
* :mod:`agents.config` - the hyperparameter configs: resolution, overrides, run settings;
* :mod:`agents.envs` - the training and evaluation environments and the evaluation of a model;
* :mod:`agents.callbacks` - the raw-cost evaluation callback and the training-episode statistics;
* :mod:`agents.hybrid` - HybridPPO, the native hybrid-action agent (``--algo hybrid_ppo``), and
  its toy env with a known optimum;
* ``agents/configs/{algo}.yaml`` - the committed hyperparameters, keyed by environment id;
* ``agents/configs/zoo/{algo}.yml`` - the same for rl-baselines3-zoo (``python -m rl_zoo3.train``);
* ``agents/pretrained/{env id}/`` - the shipped agents (runs of :mod:`agents.train`).

The algorithm registry, the run format and the harness adapter of a trained model live one floor
down, in :mod:`wag_gym.evaluation.sb3`, where the benchmark loads the agents from. The package's
own algorithm ``hybrid_ppo`` enters that registry here, by name (no torch imported), so that the
floor below finds it without importing this one.

Importing the package caps the native thread pools at one thread each (unless the variables are
already set): on the 2-core machines this project runs on, every process (the learner and each
``SubprocVecEnv`` worker, which inherits the environment) must stay single-threaded, or the BLAS /
OpenMP pools of two workers and the learner oversubscribe the cores. The variables have to be set
before numpy and torch are first imported, which is why this lives here and not in ``train.py``.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from pathlib import Path  # noqa: E402

from wag_gym.evaluation.sb3 import HYBRID_IDS, AlgoSpec, register_algo  # noqa: E402

#: The shipped pretrained agents, one run directory per environment id.
PRETRAINED_DIR = Path(__file__).resolve().parent / "pretrained"

register_algo(AlgoSpec("hybrid_ppo", "agents.hybrid", "HybridPPO", HYBRID_IDS))
