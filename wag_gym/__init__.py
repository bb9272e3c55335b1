"""wag_gym: whole-arm grasp with switching contact modes.

The paper's planar hand (fixed palm, two 2-link fingers) moving an elliptical object with rolling
and sliding contacts: the mechanics (:mod:`wag_gym.mechanics`), the initial grasp
(:mod:`wag_gym.grasp`), hybrid-plan evaluation (:mod:`wag_gym.plan`), the failure codes
(:mod:`wag_gym.failures`), trajectory export (:mod:`wag_gym.export`), the PyBullet scene
(:mod:`wag_gym.sim`), the Gymnasium environments (:mod:`wag_gym.envs`) and the evaluation
harness (:mod:`wag_gym.evaluation`). The modeling choices are documented in
``docs/modeling.md``.
"""

from wag_gym.failures import FailureCode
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
    solve_segment,
)
from wag_gym.modes import ContactMode, mode_types
from wag_gym.plan import evaluate_plan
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
    "FailureCode",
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
from wag_gym.mechanics.kernel import announce_compilation  # noqa: E402

announce_compilation()
