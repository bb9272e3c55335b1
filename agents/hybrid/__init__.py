"""A native hybrid-action agent: the contact mode and its continuous parameters learned together.

* :mod:`agents.hybrid.distribution` - :class:`HybridDistribution`: a masked categorical over the
  modes and a Gaussian per mode for its parameters (switching fraction, and ``null_motion``
  with ``redundancy=True``), the continuous log-probability of the chosen mode only;
* :mod:`agents.hybrid.policy` - :class:`HybridPolicy`, sb3-contrib's maskable actor-critic with
  that head;
* :mod:`agents.hybrid.ppo` - :class:`HybridPPO`, MaskablePPO on the flat layout of a hybrid
  action space (:func:`wag_gym.envs.encodings.hybrid_box`);
* :mod:`agents.hybrid.toy` - a Platform-like one-decision env with a known optimum.

``python -m agents.train --algo hybrid_ppo --env-id WholeArmGraspDexterousParam-v0`` trains it
(``agents/configs/hybrid_ppo.yaml``); the harness loads and runs it like the other agents.
"""

from agents.hybrid.distribution import HybridDistribution, HybridHead
from agents.hybrid.policy import HybridPolicy
from agents.hybrid.ppo import HybridActionVecEnv, HybridPPO, HybridRolloutBuffer

__all__ = [
    "HybridDistribution",
    "HybridHead",
    "HybridPolicy",
    "HybridActionVecEnv",
    "HybridPPO",
    "HybridRolloutBuffer",
]
