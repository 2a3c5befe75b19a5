"""The null-space posture controller of thesis 6.2: the projection N_null tau_pose (6.31),
(6.32) on the kinematic tree, and the joint torques tau = -J'^T F (6.17) + N_null tau_pose
with the posture PD (6.33).

Both are compiled kernels over a :class:`~wbc_bench.wbc.model.RobotState`'s tree terms
(:func:`tree_terms`); :func:`null_projector` forms the dense N_null for tests and analysis.
"""

from __future__ import annotations

import numpy as np

from wbc_bench.jit import kernel
from wbc_bench.wbc.linalg import cholesky_lower, tree_ltl, tree_solve_lt

__all__ = ["null_space_torque", "joint_torques", "tree_terms", "null_projector"]


@kernel
def null_space_torque(M, anc, depth, frames, n_frames, Jc, mass, JT, tau_pose, damping, na, out):  # pragma: no cover
    """N_null tau_pose with N_null = I - J'^T (J'^{M+})^T (6.31), (6.32), written to ``out``.

    (J'^{M+})^T = (J' M_qq^-1 J'^T)^-1 J' M_qq^-1 (the dynamically consistent inverse,
    Dietrich 2016; the thesis prints (6.32) with M_qq for M_qq^-1 inside the inverse, a
    typo: that form leaves |N J'^T| ~ 1e4 on this robot instead of ~1e-15). Neither the
    projector nor a dense factorisation is formed; the kinematic tree does the work.

    M_qq = A - m J_c^T J_c (3.20), A = M_pin,qq, is the Schur complement of the
    translational block of H = [[m I, m J_c], [m J_c^T, A]], the inertia for (base
    translation (world), joints) with the base orientation held: H^-1's joint block is
    M_qq^-1. In these coordinates frame i moves with [B_i, J_i] (B_i = [I; 0], J_i its
    Jacobian's joint block, nonzero on the joints that support it), in CoM coordinates
    with [B_i, J'_i] (3.21) and inertia diag(m I, M_qq); so, coordinate invariant,

        J' M_qq^-1 J'^T = [B, J] H^-1 [B, J]^T - B B^T / m,   J' M_qq^-1 tau = [B, J] H^-1 (0, tau).

    H is the inertia of a tree (the three base coordinates ahead of the joints), so its
    L^T L factor (:func:`~wbc_bench.wbc.linalg.tree_ltl`) has no fill-in and
    X = L^-T [[B, J]^T, (0, tau)] keeps the Jacobians' sparsity: the Gram matrix X^T X is
    accumulated per row k over the column blocks of the task frames ``frames[k,
    :n_frames[k]]`` (ascending) that can be nonzero there, and tau's column.
    Then N tau = tau - J'^T Lambda^-1 J' M_qq^-1 tau with Lambda = J' M_qq^-1 J'^T + eps I.

    ``M``: Pinocchio's M (its joint block's upper triangle is read); ``anc``, ``depth``:
    the tree of H's 3 + n coordinates (:func:`~wbc_bench.wbc.linalg.tree_ancestors`);
    ``frames``, ``n_frames``, ``Jc``, ``mass``: the RobotState's ``tree_frames``,
    ``tree_n_frames``, ``J_com_q``, ``mass``; ``JT`` = J'^T (n x 6 psi). ``na``: only the
    first ``na`` joints take part (the torque-controlled ones: the position-servoed neck
    is held rigid, so the dynamics is that of their block of M_qq, and a projection over
    all joints leaks the dropped neck components into the tasks, ~0.3 %); ``out`` is 0 on
    the others (a leaf chain of the tree: the first 3 + na coordinates are a tree too).
    Returns False if H or Lambda is not positive definite. Measured (Stand-v0, 4 frames, interleaved in one
    process): 7.5-7.8 us vs 8.8-9.3 us for the dense Cholesky of M_qq and Gram of
    L^-1 J'^T it replaced."""
    m = JT.shape[1]
    n = na
    N = n + 3
    H = np.empty((N, N))  # the upper triangle of H (what tree_ltl reads)
    for r in range(3):
        for q in range(r, 3):
            H[r, q] = mass if r == q else 0.0
        for k in range(n):
            H[r, 3 + k] = mass * Jc[r, k]
    for i in range(n):
        for k in range(i, n):
            H[3 + i, 3 + k] = M[6 + i, 6 + k]
    D = np.empty(N)
    Lc = np.empty((N, anc.shape[1]))
    if not tree_ltl(H, 0, anc, depth, D, Lc):
        return False
    w = m + 1
    X = np.zeros((N, w))  # [[B, J]^T, (0, tau)]
    for f in range(0, m, 6):
        for r in range(3):
            X[r, f + r] = 1.0
    for i in range(n):
        for c in range(m):
            X[3 + i, c] = JT[i, c]
        for r in range(3):
            for f in range(r, m, 6):
                X[3 + i, f] += Jc[r, i]  # J = J' + [J_c; 0]: exact zeros stay zero
        X[3 + i, m] = tau_pose[i]
    tree_solve_lt(D, Lc, anc, depth, X)
    G = np.zeros((w, w))  # upper triangle of X^T X
    for k in range(N):
        nf = n_frames[k]
        xt = X[k, m]
        for ia in range(nf):
            a0 = 6 * frames[k, ia]
            for a in range(a0, a0 + 6):
                xa = X[k, a]
                for b in range(a, a0 + 6):  # the diagonal block
                    G[a, b] += xa * X[k, b]
                for ib in range(ia + 1, nf):
                    b0 = 6 * frames[k, ib]
                    for b in range(b0, b0 + 6):
                        G[a, b] += xa * X[k, b]
                G[a, m] += xa * xt
    inv_m = 1.0 / mass  # - B B^T / m: every pair of translational rows along the same axis
    for a in range(m):
        if a % 6 < 3:
            for b in range(a, m, 6):
                G[a, b] -= inv_m
        G[a, a] += damping
    C = np.empty((m, m))
    if not cholesky_lower(G[:m, :m], C):  # reads the upper triangle
        return False
    z = np.empty(m)  # Lambda^-1 J' M_qq^-1 tau: forward and back substitution (one vector)
    for a in range(m):
        s = G[a, m]
        for k in range(a):
            s -= C[a, k] * z[k]
        z[a] = s / C[a, a]
    for a in range(m - 1, -1, -1):
        s = z[a]
        for k in range(a + 1, m):
            s -= C[k, a] * z[k]
        z[a] = s / C[a, a]
    for i in range(n):
        s = tau_pose[i]
        for c in range(m):
            s -= JT[i, c] * z[c]
        out[i] = s
    for i in range(n, JT.shape[0]):
        out[i] = 0.0
    return True



@kernel
def joint_torques(JT, F, M, anc, depth, frames, n_frames, Jc, mass, q, v, q_d, K_pose, D_pose, damping, null_space,
                   na, out):  # pragma: no cover - compiled
    """tau = -J'^T F (6.17) + N_null tau_pose with the posture PD tau_pose = -K (q - q_d)
    - D qdot (6.33) projected by :func:`null_space_torque` (if ``null_space``; its
    arguments M ... mass are the state's tree terms, see there)."""
    n, m = JT.shape
    if null_space:
        tp = np.empty(n)
        for j in range(n):
            tp[j] = -K_pose[j] * (q[7 + j] - q_d[j]) - D_pose[j] * v[6 + j]
        if not null_space_torque(M, anc, depth, frames, n_frames, Jc, mass, JT, tp, damping, na, out):
            return False
    else:
        out[:] = 0.0
    for j in range(n):
        s = 0.0
        for c in range(m):
            s += JT[j, c] * F[c]
        out[j] -= s
    return True



def tree_terms(st) -> tuple:
    """The state's arguments of :func:`null_space_torque` (M ... mass)."""
    return st.M_pin_upper, st.tree_anc, st.tree_depth, st.tree_frames, st.tree_n_frames, st.J_com_q, st.mass


def null_projector(M: np.ndarray, JT: np.ndarray, n_null: int, damping: float) -> np.ndarray:
    """The full matrix N_null = I - J'^T (J' M_qq^-1 J'^T + eps I)^-1 J' M_qq^-1 (6.31),
    (6.32) on the first ``n_null`` joints, zero elsewhere (``M``: the CoM-coordinate
    inertia with M_qq at [6:, 6:]; ``JT`` = J'^T, n x 6 psi)."""
    n, k = JT.shape[0], n_null
    J = JT[:k]
    Minv_JT = np.linalg.solve(M[6:6 + k, 6:6 + k], J)
    Lam = J.T @ Minv_JT
    Lam[np.diag_indices_from(Lam)] += damping
    N = np.zeros((n, n))
    N[:k, :k] = np.eye(k) - J @ np.linalg.solve(Lam, Minv_JT.T)
    return N
