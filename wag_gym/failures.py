"""Every failure code the project emits, in one enum.

The codes 22-28 are the paper's feasibility conditions (eq. 22-28); 101-110 are failures of the
inverse problem (section 4.3) found by the mechanics core; 111-115 are the environment's own
(torque limit, PyBullet execution, goal missed, a switch refused on the move, a released
link that does not leave the object).
``info["failure_code"]`` of the environment, the ``code`` of
:class:`~wag_gym.mechanics.inverse.Failure` and the verdicts of the compiled kernels are all
members (or their integer values) of :class:`FailureCode`.

>>> FailureCode(103).describe()
'outside the friction pyramid (eq. 4)'
>>> describe_failure(23)
'eq. 23: constraint count 2 n_R + n_S outside [3, n_theta]'
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["FailureCode", "describe_failure"]


class FailureCode(IntEnum):
    """A failure code: an equation number of the paper or a named failure."""

    NONE = 0
    EQ22_CONTACT_COUNT = 22
    EQ23_CONSTRAINT_COUNT = 23
    EQ24_RANK_JA = 24
    EQ25_RANK_JAMU = 25
    EQ26_RANK_GA = 26
    EQ27_RANK_GAMU = 27
    EQ28_P_MATRIX = 28
    QP_INFEASIBLE = 101
    TENSILE_NORMAL_FORCE = 102
    OUTSIDE_FRICTION_PYRAMID = 103
    CONTACT_PAST_LINK_END = 104
    PENETRATION = 105
    SEPARATION = 106
    INCONSISTENT_MODE = 107
    NON_FINITE = 109
    REFERENCE_CONTACT_EVENT = 110
    TORQUE_LIMIT = 111
    PYBULLET_EXECUTION = 112
    GOAL_MISSED = 113
    SWITCH_REFUSED = 114
    RELEASE_REFUSED = 115

    def describe(self) -> str:
        """The human-readable description of the code."""
        return _DESCRIPTIONS[self]


_DESCRIPTIONS = {
    FailureCode.NONE: "feasible",
    FailureCode.EQ22_CONTACT_COUNT: "eq. 22: more contacts than joints (n_R + n_S > n_theta)",
    FailureCode.EQ23_CONSTRAINT_COUNT: "eq. 23: constraint count 2 n_R + n_S outside [3, n_theta]",
    FailureCode.EQ24_RANK_JA: "eq. 24: rank(J_A) < 2 n_R + n_S",
    FailureCode.EQ25_RANK_JAMU: "eq. 25: rank(J_Amu) < 2 n_R + n_S",
    FailureCode.EQ26_RANK_GA: "eq. 26: rank(G_A) < 3",
    FailureCode.EQ27_RANK_GAMU: "eq. 27: rank(G_Amu) < 3",
    FailureCode.EQ28_P_MATRIX: "eq. 28: A is not a P-matrix",
    FailureCode.QP_INFEASIBLE: "QP infeasible (eq. 32)",
    FailureCode.TENSILE_NORMAL_FORCE: "tensile normal force (eq. 6)",
    FailureCode.OUTSIDE_FRICTION_PYRAMID: "outside the friction pyramid (eq. 4)",
    FailureCode.CONTACT_PAST_LINK_END: "contact past link end",
    FailureCode.PENETRATION: "link penetrates object",
    FailureCode.SEPARATION: "contact separates",
    FailureCode.INCONSISTENT_MODE: "mode inconsistent with the contacts present",
    FailureCode.NON_FINITE: "integration produced a non-finite value",
    FailureCode.REFERENCE_CONTACT_EVENT: "contact event (not handled by the reference engine)",
    FailureCode.TORQUE_LIMIT: "a planned torque exceeds the torque limit",
    FailureCode.PYBULLET_EXECUTION: "PyBullet execution failed (lost contact or drift)",
    FailureCode.GOAL_MISSED: "goal pose missed beyond goal_tolerance",
    FailureCode.SWITCH_REFUSED: "switch refused: S->R while the contact slips (the slip must stop "
    "first)",
    FailureCode.RELEASE_REFUSED: "release refused: the released link does not leave the object",
}


def describe_failure(code: int) -> str:
    """Human-readable name of a failure code (an equation number or a named failure)."""
    try:
        return FailureCode(int(code)).describe()
    except ValueError:
        return f"unknown condition {code}"
