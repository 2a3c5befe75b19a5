"""Small dense linear algebra for the tick kernels (numba): Cholesky factorisation and
triangular solves with many right-hand sides, shared by the null-space projection
(6.31)-(6.33) and the task transformation of MCB+ (6.35), (6.52).

Matrices here are at most ~40 x 40; plain loops ordered for contiguous inner loops beat
LAPACK calls (whose per-call overhead dominates at this size) inside a kernel.
"""

from __future__ import annotations

import numpy as np

from wbc_bench.jit import inline_kernel

__all__ = ["cholesky_lower", "solve_lower", "solve_lower_transposed"]


@inline_kernel
def cholesky_lower(A, L):  # pragma: no cover - compiled
    """L with L L^T = A (symmetric positive definite; only A's upper triangle is read),
    into ``L`` (its upper part is zeroed). Returns False if A is not positive definite."""
    n = A.shape[0]
    for j in range(n):
        for i in range(j):
            L[i, j] = 0.0
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        d = np.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            s = A[j, i]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    return True


@inline_kernel
def solve_lower(L, X):  # pragma: no cover - compiled
    """X <- L^-1 X in place (forward substitution, every column of X at once)."""
    n, m = X.shape
    for i in range(n):
        for k in range(i):
            lik = L[i, k]
            for c in range(m):
                X[i, c] -= lik * X[k, c]
        d = L[i, i]
        for c in range(m):
            X[i, c] /= d


@inline_kernel
def solve_lower_transposed(L, X):  # pragma: no cover - compiled
    """X <- L^-T X in place (back substitution, every column of X at once)."""
    n, m = X.shape
    for i in range(n - 1, -1, -1):
        for k in range(i + 1, n):
            lki = L[k, i]
            for c in range(m):
                X[i, c] -= lki * X[k, c]
        d = L[i, i]
        for c in range(m):
            X[i, c] /= d
