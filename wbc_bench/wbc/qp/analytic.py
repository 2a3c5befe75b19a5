"""The stacked contact map and the analytic (unconstrained) wrench distribution."""

from __future__ import annotations

from typing import Any

import numpy as np

from wbc_bench.wbc.qp.types import InvalidQPInput


# --------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------
def _as_float_array(name: str, value: Any) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidQPInput(f"{name}: not convertible to a float array ({exc})") from None


def _check_shape(name: str, arr: np.ndarray, *shapes: tuple[int, ...]) -> None:
    if arr.shape not in shapes:
        want = " or ".join(str(s) for s in shapes)
        raise InvalidQPInput(f"{name}: shape {arr.shape}, expected {want}")


def stacked_contact_map(x_ee: np.ndarray, x_c: np.ndarray,
                        out: np.ndarray | None = None) -> np.ndarray:
    """Contact map ``Ad^T = [Ad_1^T ... Ad_psi^T]`` (6 x 6 psi), thesis (3.21).

    ``Ad_i = Ad(I, x_c - x_i)`` with ``Ad(I, x) = [[I, S(x)], [0, I]]`` (3.7),
    hence ``Ad_i^T = [[I, 0], [S(x_i - x_c), I]]``: a world-aligned wrench at
    the origin of T_i is moved to the CoM frame C.

    Args:
        x_ee: (psi, 3) task-frame positions in world coordinates [m].
        x_c: (3,) CoM position [m].
        out: optional (6, 6 psi) array to fill in place.
    """
    x_ee = np.asarray(x_ee, dtype=float)
    psi = x_ee.shape[0]
    if out is None:
        out = np.zeros((6, 6 * psi))
    else:
        out[...] = 0.0
    for i in range(psi):
        r = x_ee[i] - np.asarray(x_c, dtype=float)
        c = 6 * i
        out[0, c] = out[1, c + 1] = out[2, c + 2] = 1.0
        out[3, c + 3] = out[4, c + 4] = out[5, c + 5] = 1.0
        # S(r) f = r x f
        out[3, c + 1], out[3, c + 2] = -r[2], r[1]
        out[4, c + 0], out[4, c + 2] = r[2], -r[0]
        out[5, c + 0], out[5, c + 1] = -r[1], r[0]
    return out


def _weight_matrix(Q: np.ndarray, n: int) -> np.ndarray:
    """(n,) diagonal, (n, n) full or (k, 6, 6) block weights -> (n, n)."""
    Q = np.asarray(Q, dtype=float)
    if Q.shape == (n,):
        return np.diag(Q)
    if Q.shape == (n, n):
        return Q
    if Q.ndim == 3 and Q.shape[1:] == (6, 6) and 6 * Q.shape[0] == n:
        W = np.zeros((n, n))
        for i, blk in enumerate(Q):
            W[6 * i:6 * i + 6, 6 * i:6 * i + 6] = blk
        return W
    raise InvalidQPInput(f"weights: shape {Q.shape} does not fit {n} variables")


def analytic_distribution(AdT_sup: np.ndarray, Q_sup: np.ndarray,
                          F_res: np.ndarray, F_def: np.ndarray) -> np.ndarray:
    """Closed-form wrench distribution of Remark 6.1, eq. (6.16).

    Minimises ``1/2 (F - F_def)^T Q_sup (F - F_def)`` subject to the
    underactuation constraint ``Ad_sup^T F = F_res`` (6.6), without contact
    model or torque limits::

        F_opt = (Ad_sup)^{Q+,T} F_res + N_sup F_def
        (Ad_sup)^{Q+} = (Ad_sup^T Q^-1 Ad_sup)^-1 Ad_sup^T Q^-1
        N_sup = I - (Ad_sup)^{Q+,T} Ad_sup^T

    Args:
        AdT_sup: (6, 6 psi_sup) contact map of the support end-effectors.
        Q_sup: positive definite weights, (6 psi,), (6 psi, 6 psi) or (psi, 6, 6).
        F_res: (6,) required overall support wrench at the CoM,
            ``m g0 + F_c_cpl + Ad_int^T F_int_cpl``.
        F_def: (6 psi,) default distribution.

    Returns:
        F_sup_opt (6 psi,).
    """
    AdT = np.asarray(AdT_sup, dtype=float)
    if AdT.ndim != 2 or AdT.shape[0] != 6 or AdT.shape[1] % 6:
        raise InvalidQPInput(f"AdT_sup: shape {AdT.shape}, expected (6, 6k)")
    n = AdT.shape[1]
    W = _weight_matrix(Q_sup, n)
    F_res = np.asarray(F_res, dtype=float).reshape(6)
    F_def = np.asarray(F_def, dtype=float).reshape(n)
    Winv_Ad = np.linalg.solve(W, AdT.T)  # Q^-1 Ad   (6psi x 6)
    S = AdT @ Winv_Ad  # Ad^T Q^-1 Ad (6 x 6)
    pinvT = np.linalg.solve(S, Winv_Ad.T).T  # Q^-1 Ad S^-1 = (Ad)^{Q+,T}
    N = np.eye(n) - pinvT @ AdT
    return pinvT @ F_res + N @ F_def


