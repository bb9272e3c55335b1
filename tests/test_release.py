"""Release and re-grasp (issue 14, item 4): a link leaves the object while the others hold it,
moves free, and touches down again as a contact event (docs/modeling.md §4).

The default task's whole-arm plan used throughout: finger 1's first link touches during
``-S-R`` and holds (``SS-R``, ``SS-S``) until finger 2's first link touches at 1.369 s; at that
touch finger 1's first link is released (``-SSS``, null motion +1: the free joint opens), the
hand carries the object on three contacts to 1.5 s and on (``-RSS``), and the released link
touches down again at 1.702 s.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_decisions import _assert_physics

from wag_gym.envs.whole_arm_grasp import WholeArmGraspEnv
from wag_gym.evaluation.policy import native_action
from wag_gym.failures import FailureCode
from wag_gym.modes import (
    N_MODES,
    N_RELEASE_MODES,
    ContactMode,
    action_index,
    decode_mode,
    is_canonical,
    released_link,
)

HOLD = [("-S-R", 1.0, -1.0), ("SS-R", None, 0.0), ("SS-S", 1.5, -1.0)]  # to the touch at 1.369 s
RELEASE = ("-SSS", None, 1.0)  # link 0 leaves at the touch
REGRASP = [("-RSS", 1.6, 1.0), ("-RSS", 1.75, 1.0)]  # link 0 touches down at 1.702 s


def _env(**kwargs) -> WholeArmGraspEnv:
    kwargs = {"event_rule": "decide", "redundancy": True, "release": True, **kwargs}
    env = WholeArmGraspEnv(physics="model", **kwargs)
    env.reset()
    return env


def _play(env, steps):
    info = {}
    for mode, t_next, level in steps:
        _, _, _, _, info = env.step(
            native_action(env, mode, 2.0 if t_next is None else t_next, level)
        )
        assert not info["failure"], (mode, info["failure"])
    return info


@pytest.fixture(scope="module")
def released():
    env = _env()
    _play(env, HOLD)
    assert env.continuing and env.contacts == (0, 1, 2, 3)
    state = env.snapshot()
    _play(env, [RELEASE])
    return env, state


# --- the index ---------------------------------------------------------------------------


def test_release_indices_round_trip_and_are_canonical_once():
    for contacts in [(1, 3), (0, 1, 3), (1, 2, 3), (0, 1, 2, 3)]:
        seen = {}
        for i in range(N_RELEASE_MODES):
            if not is_canonical(i, contacts):
                continue
            mode = decode_mode(i, contacts)
            assert str(mode) not in seen, (contacts, i, seen.get(str(mode)))
            seen[str(mode)] = i
            assert action_index(mode, contacts) == i
            k = released_link(i)
            assert set(mode.contacts) == set(contacts) - ({k} if k is not None else set())
        # 2^n modes on the contacts, and n releases of 2^(n-1) modes each
        n = len(contacts)
        assert len(seen) == 2**n + n * 2 ** (n - 1)
    assert not is_canonical(N_MODES * 1, (1, 3))  # releases link 0, which is not in contact
    assert not is_canonical(N_MODES * 2 + 2, (1, 3))  # the released link's slide bit set
    with pytest.raises(ValueError, match="all but one"):
        action_index("---R", (0, 1, 3))
    with pytest.raises(ValueError, match="all but one"):
        action_index("SR-R", (1, 3))


def test_without_release_the_env_is_unchanged_and_refuses_a_release():
    plain = _env(release=False)
    assert plain.action_space[0].n == N_MODES and plain.action_masks().shape == (N_MODES,)
    rel = _env()
    assert rel.action_space[0].n == N_RELEASE_MODES
    assert rel.action_masks().shape == (N_RELEASE_MODES,)
    # the same decisions without a release give the same episode, bit for bit
    for env in (plain, rel):
        _play(env, HOLD)
    why, code = plain.mode_refusal("-SSS")  # at the touch at 1.369 s, contacts (0, 1, 2, 3)
    assert code == FailureCode.INCONSISTENT_MODE and "contacts never break" in why
    for env in (plain, rel):
        _play(env, [("SSSS", None, 1.0), ("SSSS", None, 0.0)])
    assert plain.episode_cost == rel.episode_cost and plain.t == rel.t == 2.0
    assert np.array_equal(plain.theta, rel.theta)


# --- the physics of a release ----------------------------------------------------------


def test_the_released_link_moves_free_of_the_object(released):
    env, _ = released
    assert str(env.mode) == "-SSS" and env.contacts == (1, 2, 3)
    plan = env.segments[-1].plan
    gap = plan.gap[:, 0]
    assert abs(gap[0]) < 1e-9  # it leaves from contact
    assert np.all(gap[1:] > 0.0) and np.all(np.diff(gap[:50]) > 0.0)  # and opens at once
    assert gap[-1] > 5e-3  # 8 mm clear at 1.5 s
    assert np.all(np.isnan(plan.f_n[:, 0]) | (plan.f_n[:, 0] == 0.0))  # no force on it
    _assert_physics(env.task, plan)


def test_the_released_link_touches_down_again_as_an_event(released):
    env, state = released
    twin = env.planning_copy()
    _play(twin, REGRASP)
    assert twin.continuing and twin.contacts == (0, 1, 2, 3)
    assert twin.t == pytest.approx(1.702, abs=1e-3)
    touch = twin.segments[-1].plan.stop_events
    assert [e.link for e in touch] == [0] and touch[0].admissible
    # the next decision chooses any mode of the new contact set, releases included
    masked = {str(decode_mode(int(i), twin.contacts)) for i in np.flatnonzero(twin.action_masks())}
    assert masked and all(set(ContactMode(m).contacts) >= {1, 2, 3} for m in masked)


def test_an_infeasible_release_is_refused_with_its_condition(released):
    env, state = released
    twin = env.planning_copy()
    twin.restore(state)
    # releasing a distal link leaves three sliding contacts that cannot push the object
    why, code = twin.mode_refusal("S-SS")
    assert code == FailureCode.TENSILE_NORMAL_FORCE and "tensile" in why
    assert not twin.action_masks()[action_index("S-SS", twin.contacts)]
    _, _, terminated, _, info = twin.step(native_action(twin, "S-SS", 2.0, 1.0))
    assert terminated and info["failure_code"] == FailureCode.TENSILE_NORMAL_FORCE


def test_a_link_that_does_not_leave_is_refused(released):
    env, state = released
    twin = env.planning_copy()
    twin.restore(state)
    _, _, terminated, _, info = twin.step(native_action(twin, "-SSS", 2.0, -1.0))  # closes it
    assert terminated and info["failure_code"] == FailureCode.RELEASE_REFUSED
    assert info["failure_link"] == 0 and "does not leave" in info["failure"]


def test_the_encodings_refuse_a_release_env_with_a_clear_error():
    from wag_gym.envs import BoxActions, DiscreteActions, ParameterizedActions

    for wrapper in (BoxActions, DiscreteActions, ParameterizedActions):
        with pytest.raises(ValueError, match="release=True"):
            wrapper(_env())
