"""The linear inverted pendulum model with a disturbance input and its model-predictive
balancer (thesis 8.1.1, 8.1.3; Ott et al. 2013).

LIPM (8.4): the CoM at constant height z_c over a flat floor, the feet's combined CoP
p_Feet the input, the torque tau_dist about the world origin (on the floor under the CoM
setpoint) the disturbance input:

    xdd_c = omega0^2 (p_Feet - x_c) + (tau_y, -tau_x) / (m z_c),  omega0 = sqrt(g / z_c).

Its Euler discretisation with sampling T (8.10), the state zeta = (x, y, xdot, ydot), the
input u = (p_x, p_y), the disturbance e = (tau_x, tau_y); the prediction over N steps
(8.11); the cost (8.12) on the predicted states, the inputs and the residuum delta of the
soft constraint (8.13), the terminal constraint (8.14) zeta[l+N] = zeta_end. Without
inequality constraints the optimum is linear in (zeta, zeta_end, e) and the gains of the
control law (8.15)

    u[l] = K_zeta zeta[l] + K_end zeta_end + K_e e[l]

are computed once (offline) from the KKT system. The disturbance is predicted constant
over the horizon (8.1.3: "a disturbance model ... assuming that the disturbance is
constant over the complete time span of the prediction").

Interpretation of (8.13): the thesis writes delta_e = B u + E e with Q_e of size 2N x 2N;
the suite takes delta_e per prediction step as the one-step effect of input and
disturbance on the CoM's acceleration rows, delta_e[k] = -omega0^2 T u[k] + E_v e[k]
(E_v the velocity rows of E): it vanishes when the CoP balances the disturbance's torque
("a static equilibrium between the position p_Feet of the CoP and the disturbance over
the full length of the prediction").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LIPM", "LIPMMPC", "lipm_matrices", "prediction_matrices"]


def lipm_matrices(height: float, mass: float, T: float, g: float = 9.81) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A, B, E of the discretised LIPM (8.10): zeta[l+1] = A zeta[l] + B u[l] + E e[l]."""
    if not (height > 0 and mass > 0 and T > 0):
        raise ValueError(f"height={height}, mass={mass}, T={T} must be positive")
    w2 = g / height
    A = np.eye(4)
    A[0, 2] = A[1, 3] = T
    A[2, 0] = A[3, 1] = w2 * T
    B = np.zeros((4, 2))
    B[2, 0] = B[3, 1] = -w2 * T
    E = np.zeros((4, 2))
    E[2, 1] = T / (mass * height)
    E[3, 0] = -T / (mass * height)
    return A, B, E


def prediction_matrices(A: np.ndarray, B: np.ndarray, E: np.ndarray, N: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The stacked prediction (8.11) zeta_hat = A_hat zeta[l] + B_hat u_hat + E_hat e_hat
    (zeta_hat = zeta[l+1..l+N], u_hat = u[l..l+N-1], e_hat likewise)."""
    n, m = B.shape
    Ah = np.zeros((n * N, n))
    Bh = np.zeros((n * N, m * N))
    Eh = np.zeros((n * N, E.shape[1] * N))
    P = [np.eye(n)]
    for k in range(1, N + 1):
        P.append(A @ P[-1])
    for i in range(N):
        Ah[n * i:n * i + n] = P[i + 1]
        for j in range(i + 1):
            Bh[n * i:n * i + n, m * j:m * j + m] = P[i - j] @ B
            Eh[n * i:n * i + n, E.shape[1] * j:E.shape[1] * j + E.shape[1]] = P[i - j] @ E
    return Ah, Bh, Eh


@dataclass(frozen=True)
class LIPM:
    """The pendulum: CoM height (m), mass (kg), gravity (m/s^2)."""

    height: float
    mass: float
    g: float = 9.81

    @property
    def omega0(self) -> float:
        return float(np.sqrt(self.g / self.height))


class LIPMMPC:
    """The model-predictive balancer of thesis 8.1.3 with its offline gains (8.15).

    Args:
        pendulum: the LIPM (height, mass).
        T: sampling of the prediction (s).
        N: prediction steps.
        Q_state: weights (4,) of each predicted state's (x, y, xdot, ydot) (m^-2, s^2 m^-2).
        Q_u: weight of the CoP input (m^-2).
        Q_e: weight of the soft constraint's residuum (8.13) ((m/s)^-2).

    The thesis gives no horizon, sampling or weights for 8.1; the defaults are the suite's:
    N = 20 steps of T = 50 ms (1 s, several times the pendulum's 0.31 s time constant),
    the CoM position and the CoP weighted alike (1 m^-2), the velocities 0.1 s^2 m^-2, the
    soft constraint 1. With them a constant push the MPC knows (K_e) leans the CoM into
    it, one it ignores (K_e = 0) pushes the CoM back (the outcome of E16).
    """

    def __init__(self, pendulum: LIPM, T: float = 0.05, N: int = 20, Q_state: tuple[float, ...] = (1.0, 1.0, 0.1, 0.1),
                 Q_u: float = 1.0, Q_e: float = 1.0) -> None:
        if N < 2:
            raise ValueError(f"N={N}: the terminal constraint needs N >= 2 steps")
        q = np.asarray(Q_state, float)
        if q.shape != (4,) or np.any(q < 0) or Q_u <= 0 or Q_e < 0:
            raise ValueError("Q_state (4,) >= 0, Q_u > 0 and Q_e >= 0 expected")
        self.pendulum, self.T, self.N = pendulum, float(T), int(N)
        A, B, E = lipm_matrices(pendulum.height, pendulum.mass, T, pendulum.g)
        self.A, self.B, self.E = A, B, E
        Ah, Bh, Eh = prediction_matrices(A, B, E, N)
        Ebar = Eh @ np.tile(np.eye(2), (N, 1))  # the disturbance constant over the horizon
        Qz = np.kron(np.eye(N), np.diag(q))
        Bv = np.kron(np.eye(N), B[2:4])
        Ev = np.tile(E[2:4], (N, 1))
        H = Bh.T @ Qz @ Bh + Q_u * np.eye(2 * N) + Q_e * Bv.T @ Bv
        # linear terms: f = F_zeta zeta + F_e e
        F_zeta = Bh.T @ Qz @ Ah
        F_e = Bh.T @ Qz @ Ebar + Q_e * Bv.T @ Ev
        S = np.zeros((4, 4 * N))
        S[:, -4:] = np.eye(4)
        C = S @ Bh  # terminal: C u = zeta_end - S (Ah zeta + Ebar e)
        K = np.block([[H, C.T], [C, np.zeros((4, 4))]])
        Kinv = np.linalg.inv(K)
        # [u; lam] = Kinv [-(F_zeta zeta + F_e e); zeta_end - S Ah zeta - S Ebar e]
        top = Kinv[:2 * N]
        G_zeta = top[:, :2 * N] @ (-F_zeta) + top[:, 2 * N:] @ (-S @ Ah)
        G_end = top[:, 2 * N:]
        G_e = top[:, :2 * N] @ (-F_e) + top[:, 2 * N:] @ (-S @ Ebar)
        self.K_zeta, self.K_end, self.K_e = G_zeta[:2].copy(), G_end[:2].copy(), G_e[:2].copy()
        self._plan = (G_zeta, G_end, G_e)
        self._pred = (Ah, Bh, Ebar)

    def control(self, zeta: np.ndarray, e: np.ndarray | None = None, zeta_end: np.ndarray | None = None,
                use_disturbance: bool = True) -> np.ndarray:
        """The CoP (2,) of (8.15) for the state ``zeta`` (4,: CoM position relative to the
        world origin and velocity), the disturbance torque ``e`` (2,: tau_x, tau_y about the
        origin; None: 0) and the terminal state (None: 0); ``use_disturbance=False`` is
        K_e = 0 (the thesis' comparison)."""
        u = self.K_zeta @ zeta
        if zeta_end is not None:
            u = u + self.K_end @ zeta_end
        if e is not None and use_disturbance:
            u = u + self.K_e @ e
        return u

    def plan(self, zeta: np.ndarray, e: np.ndarray | None = None, zeta_end: np.ndarray | None = None
             ) -> tuple[np.ndarray, np.ndarray]:
        """The whole optimum: inputs (N, 2) and predicted states (N, 4)."""
        e = np.zeros(2) if e is None else np.asarray(e, float)
        ze = np.zeros(4) if zeta_end is None else np.asarray(zeta_end, float)
        G_zeta, G_end, G_e = self._plan
        u = G_zeta @ zeta + G_end @ ze + G_e @ e
        Ah, Bh, Ebar = self._pred
        return u.reshape(self.N, 2), (Ah @ zeta + Bh @ u + Ebar @ e).reshape(self.N, 4)
