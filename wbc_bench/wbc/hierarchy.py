"""Strict task hierarchies by dynamically consistent null-space projection (thesis 7.1,
7.2; Dietrich 2016).

A task k with Jacobian J_k (m_k x (6+n), CoM coordinates of 3.20) at priority level k maps
its control wrench F_k to the generalized forces through

    N_k J_k^T F_k,    N_k = I - J_aug^T (J_aug^{M+})^T                 (7.10), (7.11)

with J_aug the tasks of the levels above it stacked (7.4) and the dynamically consistent
pseudo-inverse J^{M+} = M^-1 J^T (J M^-1 J^T)^-1 (7.9): a lower level's wrench then
causes no acceleration of any higher level's task coordinates (J_aug M^-1 N_k = 0), the
property the decoupled closed loop (7.12) rests on. The highest level is not projected.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ["null_space_projector", "hierarchy_columns"]


def null_space_projector(M_inv: np.ndarray, J_aug: np.ndarray, damping: float = 1e-9) -> np.ndarray:
    """N = I - J_aug^T (J_aug M^-1 J_aug^T + damping I)^-1 J_aug M^-1 (7.11), (7.9), for the
    inverse inertia ``M_inv`` ((6+n) x (6+n)); the identity without a task above."""
    nv = M_inv.shape[0]
    if J_aug.shape[0] == 0:
        return np.eye(nv)
    JMi = J_aug @ M_inv
    Lam = JMi @ J_aug.T
    Lam[np.diag_indices_from(Lam)] += damping
    return np.eye(nv) - J_aug.T @ np.linalg.solve(Lam, JMi)


def hierarchy_columns(M: np.ndarray, levels: Sequence[Sequence[np.ndarray]], damping: float = 1e-9) -> list[list[np.ndarray]]:
    """The columns N_k J_t^T ((6+n) x m_t) of every task t of every level k (7.14):
    ``levels[k]`` lists the Jacobians of level k's tasks (level 0 the highest,
    unprojected). Returns them in the same nesting."""
    M_inv = np.linalg.inv(M)
    M_inv = 0.5 * (M_inv + M_inv.T)
    out, above = [], []
    for tasks in levels:
        J_aug = np.vstack(above) if above else np.zeros((0, M.shape[0]))
        N = null_space_projector(M_inv, J_aug, damping)
        out.append([N @ J.T for J in tasks])
        above.extend(tasks)
    return out
