"""The LIPM and its model-predictive balancer (thesis 8.1.1, 8.1.3): the discretised
model, the prediction, the offline gains of (8.15) against the explicit optimum, the
closed loop on the pendulum with and without the disturbance input K_e."""

import numpy as np
import pytest

from wbc_bench.wbc.lipm import LIPM, LIPMMPC, lipm_matrices, prediction_matrices

PEND = LIPM(height=0.96, mass=76.4)


def _simulate(mpc: LIPMMPC, tau: np.ndarray, use: bool, seconds: float = 6.0, x0=(0.0, 0.0, 0.0, 0.0),
              dt: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """The continuous pendulum (8.4 with the sign of 8.10) under the MPC recomputed every
    ``dt``, a constant disturbance torque ``tau`` (tau_x, tau_y) about the origin."""
    x = np.array(x0, float)
    w2 = PEND.g / PEND.height
    u = np.zeros(2)
    for _ in range(int(round(seconds / dt))):
        u = mpc.control(x, tau, use_disturbance=use)
        acc = w2 * (x[:2] - u) + np.array([tau[1], -tau[0]]) / (PEND.mass * PEND.height)
        x[2:] += dt * acc
        x[:2] += dt * x[2:]
    return x, u


def test_the_discretised_model_is_the_pendulum_euler_step():
    """(8.10): one Euler step of xdd = omega0^2 (x - p) + (tau_y, -tau_x) / (m z): a CoP
    behind the CoM accelerates it forwards (the sign of (8.10); (8.4) as printed has
    omega0^2 (p - x))."""
    T = 0.01
    A, B, E = lipm_matrices(PEND.height, PEND.mass, T)
    z = np.array([0.02, -0.01, 0.1, 0.05])
    u = np.array([-0.03, 0.02])
    e = np.array([5.0, -8.0])
    w2 = PEND.g / PEND.height
    acc = w2 * (z[:2] - u) + np.array([e[1], -e[0]]) / (PEND.mass * PEND.height)
    want = np.r_[z[:2] + T * z[2:], z[2:] + T * acc]
    assert np.allclose(A @ z + B @ u + E @ e, want, atol=1e-15)
    assert acc[0] > 0  # the CoP 5 cm behind the CoM: forwards


def test_the_prediction_stacks_the_model_steps():
    A, B, E = lipm_matrices(PEND.height, PEND.mass, 0.05)
    N = 7
    Ah, Bh, Eh = prediction_matrices(A, B, E, N)
    rng = np.random.default_rng(0)
    z0, U, W = rng.normal(size=4), rng.normal(size=(N, 2)), rng.normal(size=(N, 2))
    z, want = z0.copy(), []
    for k in range(N):
        z = A @ z + B @ U[k] + E @ W[k]
        want.append(z)
    assert np.allclose(Ah @ z0 + Bh @ U.ravel() + Eh @ W.ravel(), np.ravel(want), atol=1e-12)


def test_the_gains_are_the_optimum_and_the_plan_meets_the_terminal_constraint():
    """(8.15): u[l] = K_zeta zeta + K_end zeta_end + K_e e is the first input of the
    optimum of (8.12)-(8.14), computed here by a direct KKT solve; the predicted state
    ends at zeta_end."""
    mpc = LIPMMPC(PEND, T=0.05, N=12, Q_state=(1.0, 2.0, 0.1, 0.2), Q_u=0.5, Q_e=2.0)
    rng = np.random.default_rng(1)
    A, B, E = mpc.A, mpc.B, mpc.E
    N = mpc.N
    Ah, Bh, Eh = prediction_matrices(A, B, E, N)
    Ebar = Eh @ np.tile(np.eye(2), (N, 1))
    Qz = np.kron(np.eye(N), np.diag([1.0, 2.0, 0.1, 0.2]))
    Bv, Ev = np.kron(np.eye(N), B[2:4]), np.tile(E[2:4], (N, 1))
    for _ in range(3):
        z, e, ze = rng.normal(size=4) * 0.05, rng.normal(size=2) * 20, rng.normal(size=4) * 0.01
        H = Bh.T @ Qz @ Bh + 0.5 * np.eye(2 * N) + 2.0 * Bv.T @ Bv
        f = Bh.T @ Qz @ (Ah @ z + Ebar @ e) + 2.0 * Bv.T @ (Ev @ e)
        C = Bh[-4:]
        d = ze - (Ah @ z + Ebar @ e)[-4:]
        sol = np.linalg.solve(np.block([[H, C.T], [C, np.zeros((4, 4))]]), np.r_[-f, d])
        assert np.allclose(mpc.control(z, e, ze), sol[:2], atol=1e-9)
        u, states = mpc.plan(z, e, ze)
        assert np.allclose(u.ravel(), sol[:2 * N], atol=1e-9)
        assert np.allclose(states[-1], ze, atol=1e-9)


def test_the_closed_loop_returns_to_the_setpoint():
    mpc = LIPMMPC(PEND)
    x, _ = _simulate(mpc, np.zeros(2), True, seconds=3.0, x0=(0.03, -0.02, 0.0, 0.0))
    assert np.all(np.abs(x[:2]) < 1e-3) and np.all(np.abs(x[2:]) < 1e-3)


def test_a_known_disturbance_leans_the_com_into_it_an_unknown_one_pushes_it_back():
    """A 40 N push backwards at 1 m (tau_y = -40 Nm about the origin), constant: at steady
    state the CoP balances the torque (p = x + tau_y / (m g)) in both cases; with K_e the
    CoM leans forwards into the push (thesis E16: +1.5 cm on TORO), with K_e = 0 it is
    pushed back (thesis: -3.0 cm). Default weights: +1.5 / -4.4 cm."""
    mpc = LIPMMPC(PEND)
    tau = np.array([0.0, -40.0])
    for use in (True, False):
        x, u = _simulate(mpc, tau, use)
        assert abs(x[2]) < 1e-4
        assert u[0] == pytest.approx(x[0] + tau[1] / (PEND.mass * PEND.g), abs=1e-4)
    x_ke, _ = _simulate(mpc, tau, True)
    x_0, _ = _simulate(mpc, tau, False)
    assert x_ke[0] == pytest.approx(0.0145, abs=0.002) and x_0[0] == pytest.approx(-0.044, abs=0.003)


def test_bad_parameters_raise():
    with pytest.raises(ValueError, match="N >= 2"):
        LIPMMPC(PEND, N=1)
    with pytest.raises(ValueError, match="Q_u > 0"):
        LIPMMPC(PEND, Q_u=0.0)
    with pytest.raises(ValueError, match="positive"):
        lipm_matrices(-1.0, 70.0, 0.05)
