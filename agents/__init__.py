"""Stable-Baselines3 / sb3-contrib agents for the WholeArmGrasp environments.

* :mod:`agents.train` - the training script (``python -m agents.train --algo ppo ...``);
* :mod:`agents.common` - config loading and merging, environment construction, the algorithm
  registry, evaluation and the versions dump (one place each);
* :mod:`agents.callbacks` - the tqdm progress bar, the raw-cost evaluation callback and the
  training-episode statistics;
* ``agents/configs/{algo}.yaml`` - the committed hyperparameters, keyed by environment id.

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
