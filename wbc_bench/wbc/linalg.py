"""Small linear algebra for the tick kernels (numba): dense Cholesky factorisation and
triangular solves with many right-hand sides (the task transformation of MCB+, 6.35,
6.52; the 24 x 24 Lambda of the null-space projection, 6.31-6.33), and the tree-sparse
factorisation of a joint-space inertia (the null-space projection).

Matrices here are at most ~40 x 40; plain loops ordered for contiguous inner loops beat
LAPACK calls (whose per-call overhead dominates at this size) inside a kernel.

The joint-space inertia of a kinematic tree has the tree's sparsity: H[i, j] != 0 only
if joint i is an ancestor of joint j or vice versa. Its L^T L factorisation (Featherstone,
Rigid Body Dynamics Algorithms, 2008, 6.5, Table 6.3) causes no fill-in, and so do the
solves with it (:func:`tree_ltl`, :func:`tree_solve_lt`; the tree given by each
coordinate's ancestor list, :func:`tree_ancestors`, so that no loop chases parent links).
"""

from __future__ import annotations

import numpy as np

from wbc_bench.jit import inline_kernel

__all__ = ["cholesky_lower", "solve_lower", "solve_lower_transposed", "tree_ancestors", "tree_dense_factor", "tree_ltl",
           "tree_solve_lt"]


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


@inline_kernel
def tree_ltl(H, off, anc, depth, D, Lc):  # pragma: no cover - compiled
    """The factor L of L^T L = H[off:, off:] (Featherstone 2008, Table 6.3: the LTL
    factorisation of a tree's joint-space inertia, no fill-in) in the tree's compact form:
    ``D[k]`` = L[k, k], ``Lc[k, p]`` = L[k, anc[k, p]]. Reads the upper triangle of H
    (e.g. Pinocchio's crba). The tree: ``anc[k, :depth[k]]`` are the ancestors of
    coordinate k, nearest first (all < k; :func:`tree_ancestors`), so that the ancestors
    of anc[k, p] are anc[k, p + 1:] and every update is a contiguous row operation.
    Returns False if H is not positive definite."""
    n = D.shape[0]
    for k in range(n):
        D[k] = H[off + k, off + k]
        for p in range(depth[k]):
            Lc[k, p] = H[off + anc[k, p], off + k]
    for k in range(n - 1, -1, -1):
        d = D[k]
        if not d > 0.0:
            return False
        d = np.sqrt(d)
        D[k] = d
        dk = depth[k]
        for p in range(dk):
            Lc[k, p] /= d
        for p in range(dk):  # row i = anc[k, p] of L: L[i, anc[k, q]] = Lc[i, q - p - 1]
            i = anc[k, p]
            lki = Lc[k, p]
            D[i] -= lki * lki
            for q in range(p + 1, dk):
                Lc[i, q - p - 1] -= lki * Lc[k, q]
    return True


@inline_kernel
def tree_solve_lt(D, Lc, anc, depth, X):  # pragma: no cover - compiled
    """X <- L^-T X in place for the factor (D, Lc) of :func:`tree_ltl` (every column at
    once; a column's nonzero rows stay within the ancestors of its nonzero rows)."""
    n, m = X.shape
    for i in range(n - 1, -1, -1):
        d = D[i]
        for c in range(m):
            X[i, c] /= d
        for p in range(depth[i]):
            j = anc[i, p]
            lij = Lc[i, p]
            for c in range(m):
                X[j, c] -= lij * X[i, c]


def tree_dense_factor(D: np.ndarray, Lc: np.ndarray, anc: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """The dense lower-triangular L of the compact factor of :func:`tree_ltl` (tests)."""
    n = D.shape[0]
    L = np.diag(np.asarray(D, float))
    for k in range(n):
        L[k, anc[k, : depth[k]]] = Lc[k, : depth[k]]
    return L


def tree_ancestors(parent: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The tree of ``parent`` (parent[i] < i, -1: a root) as the ancestor lists of
    :func:`tree_ltl`: ``anc[k, :depth[k]]`` nearest first, padded with -1."""
    parent = np.asarray(parent, dtype=np.int64)
    n = parent.shape[0]
    if np.any(parent >= np.arange(n)) or np.any(parent < -1):
        raise ValueError("parent[i] must be < i (depth-first order) and >= -1")
    chains = []
    for k in range(n):
        c, i = [], parent[k]
        while i != -1:
            c.append(int(i))
            i = parent[i]
        chains.append(c)
    depth = np.array([len(c) for c in chains], dtype=np.int64)
    anc = np.full((n, max(1, int(depth.max(initial=0)))), -1, dtype=np.int64)
    for k, c in enumerate(chains):
        anc[k, : len(c)] = c
    return anc, depth
