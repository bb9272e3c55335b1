"""wag_gym: whole-arm grasp with switching contact modes.

The paper's planar hand (fixed palm, two 2-link fingers) moving an elliptical object with rolling
and sliding contacts: the mechanics (:mod:`wag_gym.mechanics`), the initial grasp
(:mod:`wag_gym.grasp`), plan evaluation (:mod:`wag_gym.plan`).
"""

from wag_gym.grasp import Grasp, initial_grasp
from wag_gym.mechanics.feasibility import (
    FeasibilityReport,
    ModeMatrices,
    check_feasibility,
    mode_matrices,
)
from wag_gym.mechanics.inverse import (
    ContactEvent,
    Failure,
    PlanResult,
    SolverSettings,
    evaluate_plan,
    solve_segment,
)
from wag_gym.modes import ContactMode, mode_types
from wag_gym.task import DEFAULT_TASK, TaskParams

__all__ = [
    "DEFAULT_TASK",
    "TaskParams",
    "ContactMode",
    "mode_types",
    "Grasp",
    "initial_grasp",
    "SolverSettings",
    "PlanResult",
    "Failure",
    "ContactEvent",
    "solve_segment",
    "evaluate_plan",
    "ModeMatrices",
    "mode_matrices",
    "FeasibilityReport",
    "check_feasibility",
]

__version__ = "0.1.0"

from wag_gym import envs  # noqa: E402, F401  (registers the Gymnasium ids)
