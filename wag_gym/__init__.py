"""wag_gym: whole-arm grasp with switching contact modes.

The paper's planar hand (fixed palm, two 2-link fingers) moving an elliptical object with rolling
and sliding contacts: the mechanics (:mod:`wag_gym.mechanics`), the initial grasp
(:mod:`wag_gym.grasp`), hybrid-plan evaluation (:mod:`wag_gym.plan`), the failure codes
(:mod:`wag_gym.failures`), trajectory export (:mod:`wag_gym.export`), the PyBullet scene
(:mod:`wag_gym.sim`), the Gymnasium environments (:mod:`wag_gym.envs`) and the evaluation
harness (:mod:`wag_gym.evaluation`). The modeling choices are documented in
``docs/modeling.md``.

Importing the package registers the Gymnasium ids and nothing else; the names below load their
modules on first use (so that ``--help`` of a command line answers at once).
"""

from __future__ import annotations

import importlib

from wag_gym import envs  # noqa: F401  (registers the Gymnasium ids; light)

#: Public names and the modules that define them.
_EXPORTS = {
    "DEFAULT_TASK": "wag_gym.task",
    "TaskParams": "wag_gym.task",
    "ContactMode": "wag_gym.modes",
    "mode_types": "wag_gym.modes",
    "FailureCode": "wag_gym.failures",
    "Grasp": "wag_gym.grasp",
    "initial_grasp": "wag_gym.grasp",
    "SolverSettings": "wag_gym.mechanics.inverse",
    "PlanResult": "wag_gym.mechanics.inverse",
    "Failure": "wag_gym.mechanics.inverse",
    "ContactEvent": "wag_gym.mechanics.inverse",
    "solve_segment": "wag_gym.mechanics.inverse",
    "evaluate_plan": "wag_gym.plan",
    "ModeMatrices": "wag_gym.mechanics.feasibility",
    "mode_matrices": "wag_gym.mechanics.feasibility",
    "FeasibilityReport": "wag_gym.mechanics.feasibility",
    "check_feasibility": "wag_gym.mechanics.feasibility",
}

__all__ = list(_EXPORTS)

__version__ = "0.2.0"


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'wag_gym' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_EXPORTS])
