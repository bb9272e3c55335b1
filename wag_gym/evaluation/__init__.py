"""The evaluation floor: one harness for every policy, the policy interface, trained agents.

* :mod:`wag_gym.evaluation.harness` - :func:`evaluate` a policy on tasks, the
  :class:`EpisodeRecord` of each episode, :func:`summarize` and the CSV/JSON writers;
* :mod:`wag_gym.evaluation.policy` - the :class:`Policy` interface (native actions) and
  :func:`native_action`;
* :mod:`wag_gym.evaluation.sb3` - the algorithms, the run format of ``agents.train`` and
  :class:`SB3Policy` / :func:`load_agent` (torch and SB3 imported only when used);
* :mod:`wag_gym.evaluation.config` - the one config loader of the project.

The baselines (:mod:`baselines`) and the agents (:mod:`agents`) build on this floor side by
side; the experiments pipeline (:mod:`experiments`) sits on top of both.
"""

from wag_gym.evaluation.harness import (
    EpisodeRecord,
    evaluate,
    summarize,
    write_records_csv,
    write_summary_json,
)
from wag_gym.evaluation.policy import Policy, native_action

__all__ = [
    "EpisodeRecord",
    "evaluate",
    "summarize",
    "write_records_csv",
    "write_summary_json",
    "Policy",
    "native_action",
]
