"""Small dense linear algebra for the compiled inner loop (matrices of size <= 7).

numpy's per-call overhead dominates on 4x4 arrays (docs/modeling.md §5), so the inner
loop uses these scalar kernels instead; the reference path of :mod:`wag_gym.mechanics.inverse`
uses numpy and qpsolvers, and the tests check that both agree.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "solve_small",
    "det_small",
    "sym_eig_min_max",
    "min_principal_minor",
    "gram",
    "matvec",
    "rmatvec",
]


@njit(cache=True, error_model="numpy")
def gram(A):
    """``A A^T`` by plain loops (numba's ``@`` calls BLAS, whose overhead dominates here)."""
    m, n = A.shape
    G = np.empty((m, m))
    for i in range(m):
        for j in range(i, m):
            s = 0.0
            for k in range(n):
                s += A[i, k] * A[j, k]
            G[i, j] = s
            G[j, i] = s
    return G


@njit(cache=True, error_model="numpy")
def matvec(A, x):
    """``A x`` by plain loops."""
    m, n = A.shape
    y = np.zeros(m)
    for i in range(m):
        s = 0.0
        for k in range(n):
            s += A[i, k] * x[k]
        y[i] = s
    return y


@njit(cache=True, error_model="numpy")
def rmatvec(A, x):
    """``A^T x`` by plain loops."""
    m, n = A.shape
    y = np.zeros(n)
    for i in range(m):
        xi = x[i]
        for k in range(n):
            y[k] += A[i, k] * xi
    return y


@njit(cache=True, error_model="numpy")
def solve_small(A, b):
    """Solve ``A x = b`` by Gaussian elimination with partial pivoting.

    Args:
        A: Square matrix, shape (n, n); not modified.
        b: Right-hand side, shape (n,).

    Returns:
        ``(x, ok)``: the solution and False when a pivot vanished (singular matrix).
    """
    n = A.shape[0]
    M = A.copy()
    x = b.copy()
    scale = 0.0
    for i in range(n):
        for j in range(n):
            scale = max(scale, abs(M[i, j]))
    tiny = 1e-14 * max(scale, 1e-300)
    for col in range(n):
        piv = col
        for r in range(col + 1, n):
            if abs(M[r, col]) > abs(M[piv, col]):
                piv = r
        if abs(M[piv, col]) <= tiny:
            return x, False
        if piv != col:
            for j in range(n):
                M[col, j], M[piv, j] = M[piv, j], M[col, j]
            x[col], x[piv] = x[piv], x[col]
        for r in range(col + 1, n):
            f = M[r, col] / M[col, col]
            if f != 0.0:
                for j in range(col, n):
                    M[r, j] -= f * M[col, j]
                x[r] -= f * x[col]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for j in range(i + 1, n):
            s -= M[i, j] * x[j]
        x[i] = s / M[i, i]
    return x, True


@njit(cache=True, error_model="numpy")
def det_small(A):
    """Determinant of a small square matrix by Gaussian elimination with partial pivoting."""
    n = A.shape[0]
    M = A.copy()
    det = 1.0
    for col in range(n):
        piv = col
        for r in range(col + 1, n):
            if abs(M[r, col]) > abs(M[piv, col]):
                piv = r
        if M[piv, col] == 0.0:
            return 0.0
        if piv != col:
            for j in range(n):
                M[col, j], M[piv, j] = M[piv, j], M[col, j]
            det = -det
        det *= M[col, col]
        for r in range(col + 1, n):
            f = M[r, col] / M[col, col]
            for j in range(col, n):
                M[r, j] -= f * M[col, j]
    return det


@njit(cache=True, error_model="numpy")
def cross_product_3x4(A):
    """Generalized cross product of the three rows of a 3x4 matrix.

    ``n_j = (-1)^j det(A without column j)``: orthogonal to every row, zero when ``A`` has rank
    below 3, so it spans the null space of a full-rank ``A``.

    Returns:
        Shape (4,), not normalised.
    """
    n = np.empty(4)
    sub = np.empty((3, 3))
    for i in range(4):
        c = 0
        for j in range(4):
            if j != i:
                for r in range(3):
                    sub[r, c] = A[r, j]
                c += 1
        n[i] = (-1.0) ** i * det_small(sub)
    return n


@njit(cache=True, error_model="numpy")
def sym_eig_min_max(S):
    """Smallest and largest eigenvalue of a small symmetric matrix (cyclic Jacobi rotations).

    Args:
        S: Symmetric matrix, shape (n, n), n >= 1; not modified.

    Returns:
        ``(lambda_min, lambda_max)``.
    """
    n = S.shape[0]
    A = S.copy()
    for _sweep in range(30):
        off = 0.0
        diag = 0.0
        for i in range(n):
            diag += A[i, i] * A[i, i]
            for j in range(i + 1, n):
                off += A[i, j] * A[i, j]
        if off <= 1e-30 * max(diag, 1e-300):
            break
        for i in range(n - 1):
            for j in range(i + 1, n):
                aij = A[i, j]
                if aij == 0.0:
                    continue
                theta = 0.5 * (A[j, j] - A[i, i]) / aij
                t = np.sign(theta) / (abs(theta) + np.sqrt(theta * theta + 1.0))
                if theta == 0.0:
                    t = 1.0
                c = 1.0 / np.sqrt(t * t + 1.0)
                s = t * c
                for k in range(n):
                    aki = A[k, i]
                    akj = A[k, j]
                    A[k, i] = c * aki - s * akj
                    A[k, j] = s * aki + c * akj
                for k in range(n):
                    aik = A[i, k]
                    ajk = A[j, k]
                    A[i, k] = c * aik - s * ajk
                    A[j, k] = s * aik + c * ajk
    lo = A[0, 0]
    hi = A[0, 0]
    for i in range(1, n):
        lo = min(lo, A[i, i])
        hi = max(hi, A[i, i])
    return lo, hi


@njit(cache=True, error_model="numpy")
def _sub_det(A, idx, k):
    """Determinant of the principal submatrix ``A[idx[:k], idx[:k]]`` for k <= 4, closed form."""
    if k == 1:
        return A[idx[0], idx[0]]
    if k == 2:
        i, j = idx[0], idx[1]
        return A[i, i] * A[j, j] - A[i, j] * A[j, i]
    if k == 3:
        i, j, l = idx[0], idx[1], idx[2]
        return (
            A[i, i] * (A[j, j] * A[l, l] - A[j, l] * A[l, j])
            - A[i, j] * (A[j, i] * A[l, l] - A[j, l] * A[l, i])
            + A[i, l] * (A[j, i] * A[l, j] - A[j, j] * A[l, i])
        )
    sub = np.empty((k, k))
    for r in range(k):
        for c in range(k):
            sub[r, c] = A[idx[r], idx[c]]
    return det_small(sub)


@njit(cache=True, error_model="numpy")
def min_principal_minor(A):
    """Smallest principal minor of ``A`` over all 2^n - 1 index subsets (P-matrix test, eq. 28).

    Each minor of order k is divided by ``max(1, max|A_ij|)^k`` so that one tolerance serves
    matrices of any scale. Minors up to order 3 are evaluated in closed form.

    Returns:
        The smallest scaled principal minor; ``A`` is a P-matrix iff it is > 0.
    """
    n = A.shape[0]
    scale = 1.0
    for i in range(n):
        for j in range(n):
            scale = max(scale, abs(A[i, j]))
    best = np.inf
    idx = np.empty(n, dtype=np.int64)
    for mask in range(1, 1 << n):
        k = 0
        for i in range(n):
            if mask & (1 << i):
                idx[k] = i
                k += 1
        best = min(best, _sub_det(A, idx, k) / scale**k)
    return best
