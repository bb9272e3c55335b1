"""Small dense kernels and the structure of the LCP matrix A (eq. 21, 28)."""

from __future__ import annotations

import numpy as np
import pytest

import wag_gym as wg
from wag_gym.mechanics.linalg import det_small, min_principal_minor, solve_small, sym_eig_min_max


def test_solve_det_eig_against_numpy():
    r = np.random.default_rng(0)
    for n in (1, 2, 3, 4, 6):
        A = r.normal(size=(n, n))
        b = r.normal(size=n)
        x, ok = solve_small(A, b)
        assert ok and np.allclose(A @ x, b, atol=1e-12)
        assert det_small(A) == pytest.approx(np.linalg.det(A), rel=1e-10)
        S = A @ A.T
        lo, hi = sym_eig_min_max(S)
        ev = np.linalg.eigvalsh(S)
        assert lo == pytest.approx(ev[0], rel=1e-9, abs=1e-12) and hi == pytest.approx(
            ev[-1], rel=1e-12
        )
    _, ok = solve_small(np.array([[1.0, 2.0], [2.0, 4.0]]), np.ones(2))
    assert not ok


@pytest.mark.parametrize(
    "A, is_p",
    [
        (np.eye(3), True),
        (np.array([[2.0, -1.0], [-1.0, 2.0]]), True),
        (np.array([[1.0, 3.0], [-3.0, 1.0]]), True),  # non-symmetric P-matrix
        (
            np.array([[1.0, -3.0, 0], [0, 1.0, -3.0], [-3.0, 0, 1.0]]),
            False,
        ),  # det < 0, all diagonals > 0
        (np.array([[1.0, 2.0], [2.0, 1.0]]), False),  # symmetric indefinite
        (np.array([[0.0, 1.0], [-1.0, 1.0]]), False),  # zero principal minor
        (np.array([[1.0, 2.0, 0, 0], [0, 1.0, 2.0, 0], [0, 0, 1.0, 2.0], [2.0, 0, 0, 1.0]]), False),
    ],
)
def test_p_matrix_test_on_known_matrices(A, is_p):
    assert (min_principal_minor(A) > 1e-12) is is_p


def test_p_matrix_matches_brute_force():
    import itertools

    r = np.random.default_rng(1)
    for _ in range(200):
        A = r.normal(size=(4, 4)) + 2 * np.eye(4)
        minors = [
            np.linalg.det(A[np.ix_(i, i)])
            for k in range(1, 5)
            for i in itertools.combinations(range(4), k)
        ]
        scale = max(1.0, np.abs(A).max())
        scaled = [
            np.linalg.det(A[np.ix_(i, i)]) / scale**k
            for k in range(1, 5)
            for i in itertools.combinations(range(4), k)
        ]
        assert (min(minors) > 0) == (min_principal_minor(A) > 0)
        assert min_principal_minor(A) == pytest.approx(min(scaled), rel=1e-9, abs=1e-12)


def test_rolling_full_rank_mode_has_symmetric_positive_definite_A(task, grasp):
    mm = wg.mode_matrices(task, task.q_start, grasp.theta, "-R-R")
    assert mm.A.shape == (4, 4)
    assert np.allclose(mm.A, mm.A.T, atol=1e-12)
    assert np.linalg.eigvalsh(mm.A).min() > 0
    # eq. 21 assembled independently with numpy
    Mo = np.diag([task.object_mass, task.object_mass, task.object_inertia])
    from wag_gym.mechanics.hand import hand_dynamics

    Ma = hand_dynamics(task.packed(), grasp.theta, np.zeros(4))[0]
    M = np.block([[Mo, np.zeros((3, 4))], [np.zeros((4, 3)), Ma]])
    left = np.hstack([mm.G_A.T, -mm.J_A])
    right = np.hstack([mm.G_Amu.T, -mm.J_Amu])
    assert np.allclose(mm.A, left @ np.linalg.solve(M, right.T), atol=1e-12)


def test_sliding_mode_makes_A_non_symmetric_and_uses_corrected_B_mu(task, grasp):
    mm = wg.mode_matrices(task, task.q_start, grasp.theta, "-S-R", slip=[0, 1.0, 0, 0])
    assert not np.allclose(mm.A, mm.A.T)
    # f_A = [f_NS, f_NR, f_TR]: B_mu f >= 0 must mean f_N >= 0 and |f_T| <= mu f_N
    B = mm.B_mu
    mu = task.mu
    inside = np.array([1.0, 2.0, 0.9 * mu * 2.0])
    outside = np.array([1.0, 2.0, 1.1 * mu * 2.0])
    tensile = np.array([-1.0, 2.0, 0.0])
    assert np.all(B @ inside >= 0)
    assert np.any(B @ outside < 0)
    assert np.any(B @ tensile < 0)
    # G_Amu replaces the sliding column by G_N + G_T U with U = -mu sign(v_T) (eq. 9-13)
    assert np.allclose(mm.G_Amu[:, 0], mm.G_N[1] - mu * mm.G_T[1])
    assert np.allclose(mm.J_Amu[0], mm.J_N[1] - mu * mm.J_T[1])
