"""Tests of the wrench distribution cQP (Henze 2019, 6.9-6.16, 6.108-6.112)."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from wbc_bench.wbc.qp import (
    G0,
    InvalidQPInput,
    DaqpBackend,
    QPBackend,
    QPStatus,
    UnknownBackend,
    WrenchDistributionQP,
    analytic_distribution,
    available_backends,
    make_backend,
    register_backend,
    stacked_contact_map,
)

# daqp's warm-started model (not the default since a cold solve is faster on these
# problems) goes through the same tests as every backend
register_backend("daqp_warm", lambda **o: DaqpBackend(reuse_model=True, **o))
BACKENDS = available_backends()
#: Backends that solve the QP exactly (active-set).  OSQP (ADMM) resolves the
#: dominant residuum (Q_c) well but not the low-priority null-space
#: distribution when Q_c / Q_sup is large: measured 0.08 % (Q_c/Q_sup = 1e4)
#: to ~40 % (1e8, no active row, so no polishing) relative error in F.
EXACT_BACKENDS = tuple(b for b in BACKENDS if b != "osqp")
MASS = 76.4  # TORO [kg]
MG = MASS * 9.81
FOOT_PX = (-0.08, 0.13)
FOOT_PY = (-0.045, 0.045)
MU = 0.5
F_MIN = 50.0


# --------------------------------------------------------------------------
# Inline contact model (thesis 3.42) and problem generators
# --------------------------------------------------------------------------
def rect_contact_rows(px=FOOT_PX, py=FOOT_PY, mu=MU, f_min=F_MIN):
    """11-row rectangular contact with rotational friction, local frame, (3.42).

    Rows: unilaterality, 4 CoP rows (3.36), |f_x| <= mu~ f_z (3.37), and the
    4 rotational-friction rows (3.41) with mu~ = mu / sqrt(2).  The CoP rows
    use tau = p x f, i.e. p_x = -tau_y / f_z and p_y = tau_x / f_z, which is
    the convention the friction rows (3.38)-(3.41) are derived with.  (The
    transcription of (3.36)/(3.42) at hand has the opposite sign and puts the
    tau_x entries of rows 4-5 in the tau_y column; the polyhedron used here is
    the physically consistent one.)
    """
    (pxn, pxx), (pyn, pyx) = px, py
    m = mu / np.sqrt(2.0)
    A = np.array([
        [0, 0, -1, 0, 0, 0],
        [0, 0, pxn, 0, 1, 0],
        [0, 0, -pxx, 0, -1, 0],
        [0, 0, pyn, -1, 0, 0],
        [0, 0, -pyx, 1, 0, 0],
        [1, 0, -m, 0, 0, 0],
        [-1, 0, -m, 0, 0, 0],
        [0, -pxn, m * pxn, 0, -m, 1],
        [0, pxn, m * pxn, 0, -m, -1],
        [0, pxx, -m * pxx, 0, m, -1],
        [0, -pxx, -m * pxx, 0, m, 1],
    ], dtype=float)
    b = np.zeros(11)
    b[0] = -f_min
    return A, b


def rot_z(yaw):
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def world_rows(A_local, R):
    """Rows for world-aligned wrenches: ^iF = blockdiag(R^T, R^T) F."""
    T = np.zeros((6, 6))
    T[:3, :3] = R.T
    T[3:, 3:] = R.T
    return A_local @ T


def two_feet_problem(rng, disturbance=1.0, n_joints=25, tau_max=1e9):
    """A random double-support problem of TORO size (psi = 2)."""
    A_loc, b_loc = rect_contact_rows()
    x_feet = np.array([[0.0, 0.1, 0.0], [0.0, -0.1, 0.0]])
    x_feet[:, :2] += rng.uniform(-0.05, 0.05, (2, 2))
    yaw = rng.uniform(-0.3, 0.3, 2)
    x_c = np.array([0.0, 0.0, 0.9]) + rng.uniform([-0.05, -0.06, -0.05], [0.05, 0.06, 0.05])
    AdT = stacked_contact_map(x_feet, x_c)
    F_c_cpl = disturbance * rng.normal(0.0, [80.0, 80.0, 100.0, 40.0, 40.0, 15.0])
    F_c_des = MG * G0 / 9.81 + F_c_cpl
    F_def = np.tile([0.0, 0.0, MG / 2, 0.0, 0.0, 0.0], 2)
    weights = np.tile([1.0, 1.0, 1.0, 10.0, 10.0, 10.0], 2)
    Q_c = np.array([1e4, 1e4, 1e4, 1e4, 1e4, 1e4])
    A_c = np.vstack([world_rows(A_loc, rot_z(y)) for y in yaw])
    b_c = np.concatenate([b_loc, b_loc])
    JT = rng.normal(0.0, 0.3, (n_joints, 12))
    return dict(AdT=AdT, F_c_des=F_c_des, F_ref=F_def, weights=weights, Q_c=Q_c,
                A_contact=A_c, b_contact=b_c, support=np.array([True, True]),
                JT=JT, tau_max=np.full(n_joints, tau_max))


def contact_violation(p, F):
    """Independent check of (6.111) for the support end-effectors."""
    A, b = p["A_contact"], p["b_contact"]
    viol = []
    r0 = 0
    for i, sup in enumerate(p["support"]):
        rows = slice(r0, r0 + 11)
        r0 += 11
        if sup:
            viol.append(np.max(A[rows] @ F[6 * i:6 * i + 6] - b[rows]))
    return max(viol)


# --------------------------------------------------------------------------
# Remark 6.1, eq. (6.16)
# --------------------------------------------------------------------------
def random_support_geometry(rng, psi):
    x_ee = rng.uniform([-0.4, -0.4, 0.0], [0.4, 0.4, 0.8], (psi, 3))
    x_c = np.array([0.0, 0.0, 0.9]) + rng.uniform(-0.05, 0.05, 3)
    AdT = stacked_contact_map(x_ee, x_c)
    Q = rng.uniform(1.0, 10.0, 6 * psi)
    F_def = np.tile([0.0, 0.0, MG / psi, 0.0, 0.0, 0.0], psi) + rng.normal(0, 20.0, 6 * psi)
    F_res = MG * G0 / 9.81 + rng.normal(0, [50, 50, 80, 30, 30, 10])
    return AdT, Q, F_res, F_def


@pytest.mark.parametrize("psi", [2, 4])
def test_analytic_distribution_solves_equality_constrained_problem(psi):
    rng = np.random.default_rng(10 + psi)
    AdT, Q, F_res, F_def = random_support_geometry(rng, psi)
    F = analytic_distribution(AdT, Q, F_res, F_def)
    # Independent: KKT system of min 1/2|F - F_def|_Q^2 s.t. Ad^T F = F_res.
    n = 6 * psi
    K = np.zeros((n + 6, n + 6))
    K[:n, :n] = np.diag(Q)
    K[:n, n:] = AdT.T
    K[n:, :n] = AdT
    sol = np.linalg.solve(K, np.concatenate([Q * F_def, F_res]))
    np.testing.assert_allclose(F, sol[:n], rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(AdT @ F, F_res, rtol=0, atol=1e-9)
    # F_def only acts in the null space of Ad^T: shifting it along Ad^T's
    # row space changes nothing.
    shift = np.linalg.solve(np.diag(Q), AdT.T @ rng.normal(size=6))
    F2 = analytic_distribution(AdT, Q, F_res, F_def + shift)
    np.testing.assert_allclose(F2, F, rtol=1e-9, atol=1e-8)
    # block-weight form gives the same answer
    blocks = np.stack([np.diag(Q[6 * i:6 * i + 6]) for i in range(psi)])
    np.testing.assert_allclose(analytic_distribution(AdT, blocks, F_res, F_def), F, rtol=1e-12)


def _penalty_bound(AdT, Q_eff, q_c, F_res, F_def):
    """Bound of |F_qp - F_6.16| for Q_c = q_c I, all rows inactive.

    With S = Ad^T Q^-1 Ad and lambda* = S^-1 (Ad^T F_def - F_res) the
    multiplier of (6.15), the penalty solution is
    F_p = F_def - Q^-1 Ad (S + Q_c^-1)^-1 (Ad^T F_def - F_res), hence
    F_p - F* = Q^-1 Ad (S + Q_c^-1)^-1 Q_c^-1 lambda*  and
    |F_p - F*| <= |Q^-1 Ad| |S^-1| |lambda*| / q_c.
    """
    QinvAd = AdT.T / Q_eff[:, None]
    S = AdT @ QinvAd
    lam = np.linalg.solve(S, AdT @ F_def - F_res)
    return np.linalg.norm(QinvAd, 2) * np.linalg.norm(np.linalg.inv(S), 2) * np.linalg.norm(lam) / q_c


@pytest.mark.parametrize("backend", EXACT_BACKENDS)
@pytest.mark.parametrize("psi", [2, 4])
def test_qp_without_active_rows_matches_remark_6_1(psi, backend):
    rng = np.random.default_rng(20 + psi)
    reg = 1e-8
    q_c = 1e8
    for _ in range(3):
        AdT, Q, F_res, F_def = random_support_geometry(rng, psi)
        A_loc, b_loc = rect_contact_rows()
        qp = WrenchDistributionQP(psi, [11] * psi, 25, solver=backend, regularization=reg)
        qp.update(AdT, F_res, F_def, Q, np.full(6, q_c),
                  np.vstack([A_loc] * psi), np.full(11 * psi, 1e9), np.ones(psi, bool),
                  rng.normal(0, 0.3, (25, 6 * psi)), np.full(25, 1e9))
        sol = qp.solve()
        assert sol.status is QPStatus.OPTIMAL
        # The regularisation is part of the QP's cost: compare with Q + eps I.
        Q_eff = Q + reg
        F_star = analytic_distribution(AdT, Q_eff, F_res, F_def)
        bound = _penalty_bound(AdT, Q_eff, q_c, F_res, F_def)
        err = np.linalg.norm(sol.F - F_star)
        assert bound < 1e-7 * np.linalg.norm(F_star)  # the choice of q_c is adequate
        # measured error within the penalty bound + a numerical allowance of
        # cond(H) * eps * |F| (H has condition ~ q_c |S| / min Q ~ 1e9)
        numerical = np.linalg.cond(qp.H) * np.finfo(float).eps * np.linalg.norm(F_star)
        assert err <= bound + numerical
        assert err <= 1e-6 * np.linalg.norm(F_star)


@pytest.mark.skipif("osqp" not in BACKENDS, reason="osqp not installed")
@pytest.mark.parametrize("psi", [2, 4])
def test_osqp_matches_remark_6_1_in_the_com_wrench(psi):
    """OSQP: the CoM wrench Ad^T F (priority 2) is right; F itself is not exact."""
    rng = np.random.default_rng(20 + psi)
    AdT, Q, F_res, F_def = random_support_geometry(rng, psi)
    A_loc, _ = rect_contact_rows()
    qp = WrenchDistributionQP(psi, [11] * psi, 25, solver="osqp")
    qp.update(AdT, F_res, F_def, Q, np.full(6, 1e8), np.vstack([A_loc] * psi),
              np.full(11 * psi, 1e9), np.ones(psi, bool), rng.normal(0, 0.3, (25, 6 * psi)),
              np.full(25, 1e9))
    sol = qp.solve()
    assert sol.status is QPStatus.OPTIMAL
    F_star = analytic_distribution(AdT, Q + 1e-8, F_res, F_def)
    np.testing.assert_allclose(AdT @ sol.F, AdT @ F_star, rtol=0, atol=1e-3)


def test_penalty_solution_converges_to_6_16_like_one_over_qc():
    """The soft residuum (6.10) tends to the hard constraint (6.6) as 1/Q_c."""
    rng = np.random.default_rng(3)
    AdT, Q, F_res, F_def = random_support_geometry(rng, 2)
    F_star = analytic_distribution(AdT, Q, F_res, F_def)
    errs = []
    for q_c in (1e2, 1e3, 1e4, 1e5):
        H = q_c * AdT.T @ AdT + np.diag(Q)
        F_p = np.linalg.solve(H, q_c * AdT.T @ F_res + Q * F_def)
        err = np.linalg.norm(F_p - F_star)
        assert err <= _penalty_bound(AdT, Q, q_c, F_res, F_def) * (1 + 1e-9)
        errs.append(err)
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    np.testing.assert_allclose(ratios, 10.0, rtol=0.05)


# --------------------------------------------------------------------------
# Contact model, agreement between backends, torque limits
# --------------------------------------------------------------------------
def _solve_set(backend, problems, n_joints=25):
    qp = WrenchDistributionQP(2, [11, 11], n_joints, solver=backend)
    out = []
    for p in problems:
        qp.update(**p)
        out.append(qp.solve())
    return qp, out


def _random_problems(n, seed, **kw):
    rng = np.random.default_rng(seed)
    return [two_feet_problem(rng, **kw) for _ in range(n)]


@pytest.mark.parametrize("backend", EXACT_BACKENDS)
def test_every_solution_satisfies_contact_rows(backend):
    problems = _random_problems(150, seed=1, disturbance=1.5)
    qp, sols = _solve_set(backend, problems)
    assert qp.n_fallbacks == 0
    n_active = 0
    for p, s in zip(problems, sols):
        assert s.status is QPStatus.OPTIMAL
        v = contact_violation(p, s.F)
        assert v <= 1e-7
        n_active += v > -1e-6
    # the set is meaningful: a good share of the problems hits the contact model
    assert n_active >= 0.3 * len(problems)


@pytest.mark.skipif("osqp" not in BACKENDS, reason="osqp not installed")
def test_osqp_solutions_satisfy_contact_rows_to_its_tolerance():
    """OSQP: polished results are exact; unpolished ones miss rows by <= 1e-4."""
    problems = _random_problems(150, seed=1, disturbance=1.5)
    qp, sols = _solve_set("osqp", problems)
    assert qp.feasibility_tol == 1e-4
    assert qp.n_fallbacks <= 0.05 * len(problems)
    worst = max(contact_violation(p, s.F) for p, s in zip(problems, sols) if s.ok)
    assert worst <= 1e-4


def test_all_backends_agree_on_com_wrench():
    problems = _random_problems(120, seed=2, disturbance=1.5, tau_max=120.0)
    results = {b: _solve_set(b, problems)[1] for b in BACKENDS}
    ref = results[BACKENDS[0]]
    n_torque_active = 0
    for k, p in enumerate(problems):
        w_ref = p["AdT"] @ ref[k].F
        n_torque_active += np.max(np.abs(p["JT"] @ ref[k].F)) > 120.0 - 1e-6
        for b in BACKENDS[1:]:
            s = results[b][k]
            assert s.status is QPStatus.OPTIMAL, (b, k, s.backend_status)
            np.testing.assert_allclose(p["AdT"] @ s.F, w_ref, rtol=0, atol=1e-3)
    assert n_torque_active >= 5  # active torque rows are part of the comparison


@pytest.mark.parametrize("backend", BACKENDS)
def test_torque_limits_respected_when_active(backend):
    rng = np.random.default_rng(5)
    p = two_feet_problem(rng, disturbance=0.5)
    qp = WrenchDistributionQP(2, [11, 11], 25, solver=backend)
    qp.update(**p)
    free = qp.solve()
    tau_free = np.abs(p["JT"] @ free.F)
    # tighten the 5 most loaded joints to 60 % of their unconstrained torque
    tau_max = np.full(25, 1e9)
    idx = np.argsort(tau_free)[-5:]
    tau_max[idx] = 0.6 * tau_free[idx]
    p["tau_max"] = tau_max
    qp.update(**p)
    s = qp.solve()
    assert s.status is QPStatus.OPTIMAL
    tau = p["JT"] @ s.F  # = -tau of (6.17)
    assert np.all(np.abs(tau) <= tau_max + 1e-7)
    assert np.sum(np.abs(tau) >= tau_max - 1e-6) >= 1  # some limit is active
    assert contact_violation(p, s.F) <= 1e-7
    assert np.any(tau_free[idx] > tau_max[idx] + 1.0)


# --------------------------------------------------------------------------
# Support / interaction by weights (6.108-6.110)
# --------------------------------------------------------------------------
# (Q_c, Q_int, tolerance on |F_int + F_cpl| / |F_cpl|) with Q_sup = 1.  The
# deviation is O(Q_sup / Q_int): measured 1.8e-4 at Q_int = 1e4, 1.9e-3 at 1e3.
# OSQP does not converge within 20000 iterations for Q_c / Q_sup >= 1e6 here,
# so it is tested with milder (still Table 6.1-ordered) weights.
INTERACTION_CASES = [(b, 1e8, 1e4, 1e-3) for b in EXACT_BACKENDS]
if "osqp" in BACKENDS:
    INTERACTION_CASES.append(("osqp", 1e5, 1e3, 3e-3))


@pytest.mark.parametrize("backend, q_c, q_int, tol", INTERACTION_CASES)
def test_interaction_end_effector_reproduces_minus_compliance(backend, q_c, q_int, tol):
    rng = np.random.default_rng(7)
    A_loc, b_loc = rect_contact_rows()
    hand_A, hand_b = rect_contact_rows(px=(-0.03, 0.03), py=(-0.03, 0.03), f_min=10.0)
    x_ee = np.array([[0.0, 0.1, 0.0], [0.0, -0.1, 0.0], [0.35, 0.25, 1.0], [0.35, -0.25, 1.0]])
    x_c = np.array([0.02, 0.0, 0.9])
    AdT = stacked_contact_map(x_ee, x_c)
    # hand compliances: the hands pull up/back, i.e. -F_cpl violates the hand
    # contact model (f_z < f_min) -> its rows must be switched off.
    F_cpl = np.concatenate([[-10.0, 5.0, 30.0, 1.0, -2.0, 0.5], [-10.0, -5.0, 30.0, -1.0, -2.0, -0.5]])
    q_sup = 1.0
    F_ref = np.concatenate([[0, 0, MG / 2, 0, 0, 0], [0, 0, MG / 2, 0, 0, 0], -F_cpl])
    weights = np.concatenate([np.full(12, q_sup), np.full(12, q_int)])
    F_c_des = MG * G0 / 9.81 + np.array([5.0, -3.0, 0.0, 1.0, 2.0, 0.0])
    support = np.array([True, True, False, False])
    qp = WrenchDistributionQP(4, [11] * 4, 25, solver=backend)
    qp.update(AdT, F_c_des, F_ref, weights, np.full(6, q_c),
              [A_loc, A_loc, hand_A, hand_A], [b_loc, b_loc, hand_b, hand_b], support,
              rng.normal(0, 0.3, (25, 24)), np.full(25, 1e9))
    s = qp.solve()
    assert s.status is QPStatus.OPTIMAL
    F_int = s.F[12:]
    assert np.max(hand_A @ F_int[:6] - hand_b) > 1.0  # rows really are off
    # Q_int >> Q_sup: F_int = -F_cpl up to O(q_sup / q_int)
    assert np.linalg.norm(F_int + F_cpl) <= tol * np.linalg.norm(F_cpl)
    if backend in EXACT_BACKENDS:
        # stationarity of (6.108) in F_int (hand rows off), which is what makes
        # the deviation O(Q_sup / Q_int): Q_int (F_int - F_ref) = -Ad_int Q_c dc
        dc = AdT @ s.F - F_c_des
        np.testing.assert_allclose(F_int + F_cpl, -(AdT[:, 12:].T @ (q_c * dc)) / (q_int + 1e-8),
                                   rtol=1e-3, atol=1e-6)
    # the feet then follow Remark 6.1 with F_res = m g0 + F_c_cpl + Ad_int^T F_int_cpl (6.6)
    assert contact_violation(dict(A_contact=np.vstack([A_loc] * 2), b_contact=np.r_[b_loc, b_loc],
                                  support=[True, True]), s.F[:12]) < -1e-3
    F_res = F_c_des + AdT[:, 12:] @ F_cpl
    np.testing.assert_allclose(AdT[:, :12] @ s.F[:12], F_res, rtol=0, atol=tol * np.linalg.norm(F_cpl))
    if backend in EXACT_BACKENDS:  # OSQP's null-space distribution is ~5 N off here
        F_sup = analytic_distribution(AdT[:, :12], np.full(12, q_sup), F_res, F_ref[:12])
        np.testing.assert_allclose(s.F[:12], F_sup, rtol=0, atol=tol * np.linalg.norm(F_cpl))
    # switching the same ee to support (rows on, low weight) on the same object
    qp.update(AdT, F_c_des, np.concatenate([F_ref[:12], [0, 0, 20.0, 0, 0, 0] * 2]),
              np.full(24, q_sup), np.full(6, q_c),
              [A_loc, A_loc, hand_A, hand_A], [b_loc, b_loc, hand_b, hand_b], np.ones(4, bool),
              rng.normal(0, 0.3, (25, 24)), np.full(25, 1e9))
    s2 = qp.solve()
    assert s2.status is QPStatus.OPTIMAL
    assert np.max(hand_A @ s2.F[12:18] - hand_b) <= 1e-7
    np.testing.assert_allclose(AdT @ s2.F, F_c_des, atol=1e-2)


@pytest.mark.parametrize("backend", BACKENDS)
def test_switching_a_loaded_support_to_interaction_on_the_fly(backend):
    """Contact release (6.7.3): rows that were active get b -> inf next tick."""
    rng = np.random.default_rng(13)
    p = two_feet_problem(rng, disturbance=1.5)
    qp = WrenchDistributionQP(2, [11, 11], 25, solver=backend)
    qp.update(**p)
    s0 = qp.solve()
    assert s0.status is QPStatus.OPTIMAL
    assert contact_violation({**p, "support": [False, True]}, s0.F) > -1e-4  # ee 1 rows active
    # release ee 1: interaction with F_ref = 0 and a high weight, same object
    weights = p["weights"].copy()
    weights[6:] = 1e3
    F_ref = p["F_ref"].copy()
    F_ref[6:] = 0.0
    qp.update(**{**p, "support": np.array([True, False]), "weights": weights, "F_ref": F_ref})
    s1 = qp.solve()
    assert s1.status is QPStatus.OPTIMAL and np.all(np.isfinite(s1.F))
    assert np.linalg.norm(s1.F[6:]) < np.linalg.norm(s0.F[6:])
    assert contact_violation({**p, "support": [True, False]}, s1.F) <= 1e-4


# --------------------------------------------------------------------------
# Failure policy and input validation
# --------------------------------------------------------------------------
def _contradict(p):
    """ee 0: f_z >= 50 (row 0) and f_z <= 10 (row 1 replaced)."""
    p = dict(p)
    A = p["A_contact"].copy()
    b = p["b_contact"].copy()
    A[1] = [0, 0, 1, 0, 0, 0]
    b[1] = 10.0
    p["A_contact"], p["b_contact"] = A, b
    return p


@pytest.mark.parametrize("backend", BACKENDS)
def test_infeasible_problem_returns_last_solution_as_fallback(backend):
    rng = np.random.default_rng(9)
    p = two_feet_problem(rng)
    qp = WrenchDistributionQP(2, [11, 11], 25, solver=backend)
    qp.update(**p)
    s0 = qp.solve()
    assert s0.status is QPStatus.OPTIMAL and s0.n_fallbacks == 0
    qp.update(**_contradict(two_feet_problem(rng)))
    s1 = qp.solve()  # must not raise
    assert s1.status is QPStatus.FALLBACK
    assert s1.n_fallbacks == 1 and qp.n_fallbacks == 1
    np.testing.assert_array_equal(s1.F, s0.F)
    s0.F[:] = 0.0  # the caller owns the returned arrays
    qp.update(**_contradict(p))
    s1b = qp.solve()
    assert s1b.status is QPStatus.FALLBACK and s1b.n_fallbacks == 2
    assert np.linalg.norm(s1b.F) > 100.0
    # and it recovers on the next feasible tick
    qp.update(**p)
    s2 = qp.solve()
    assert s2.status is QPStatus.OPTIMAL and s2.n_fallbacks == 2
    np.testing.assert_allclose(p["AdT"] @ s2.F, p["AdT"] @ s1b.F, atol=1e-3)


@pytest.mark.parametrize("backend", BACKENDS)
def test_infeasible_first_tick_falls_back_to_unconstrained_least_squares(backend):
    rng = np.random.default_rng(11)
    p = _contradict(two_feet_problem(rng))
    qp = WrenchDistributionQP(2, [11, 11], 25, solver=backend)
    qp.update(**p)
    s = qp.solve()
    assert s.status is QPStatus.FALLBACK and s.n_fallbacks == 1
    H = p["Q_c"][0] * p["AdT"].T @ p["AdT"] + np.diag(p["weights"] + 1e-8)
    g = p["Q_c"][0] * p["AdT"].T @ p["F_c_des"] + p["weights"] * p["F_ref"]
    np.testing.assert_allclose(s.F, np.linalg.solve(H, g), rtol=1e-8, atol=1e-6)


def test_invalid_inputs_raise_typed_errors():
    rng = np.random.default_rng(0)
    p = two_feet_problem(rng)
    qp = WrenchDistributionQP(2, [11, 11], 25)
    for key, bad in [("AdT", np.zeros((6, 11))), ("F_c_des", np.zeros(5)),
                     ("weights", np.zeros((2, 6))), ("JT", np.zeros((24, 12))),
                     ("A_contact", np.zeros((21, 6))), ("support", np.ones(3, bool))]:
        with pytest.raises(InvalidQPInput):
            qp.update(**{**p, key: bad})
    for key in ("AdT", "F_c_des", "F_ref", "A_contact", "JT"):
        bad = np.array(p[key], dtype=float)
        bad.flat[0] = np.nan
        with pytest.raises(InvalidQPInput, match="NaN"):
            qp.update(**{**p, key: bad})
    bad_b = p["b_contact"].copy()
    bad_b[3] = np.nan
    with pytest.raises(ValueError):  # InvalidQPInput is a ValueError
        qp.update(**{**p, "b_contact": bad_b})
    with pytest.raises(InvalidQPInput):
        qp.update(**{**p, "tau_max": -np.ones(25)})
    with pytest.raises(InvalidQPInput):
        qp.update(**{**p, "weights": -np.ones(12)})
    with pytest.raises(UnknownBackend):
        WrenchDistributionQP(2, [11, 11], 25, solver="cplex")
    # a solve after a rejected update does not use the half-written data
    qp.update(**p)
    good = qp.solve()
    assert good.status is QPStatus.OPTIMAL
    with pytest.raises(InvalidQPInput):
        qp.update(**{**p, "F_ref": np.full(12, np.nan)})
    after = qp.solve()
    assert after.status is QPStatus.FALLBACK and after.n_fallbacks == 1
    np.testing.assert_array_equal(after.F, good.F)
    # +inf is a valid "switched off" bound
    qp.update(**{**p, "b_contact": np.full(22, np.inf), "tau_max": np.full(25, np.inf)})
    assert qp.solve().status is QPStatus.OPTIMAL


# --------------------------------------------------------------------------
# Plumbing
# --------------------------------------------------------------------------
def test_backend_registry_and_protocol():
    assert BACKENDS[0] == "daqp"
    assert {"daqp", "osqp", "quadprog"} <= set(BACKENDS)
    for name in BACKENDS:
        assert isinstance(make_backend(name), QPBackend)


def test_contact_map_moves_wrenches_to_com():
    rng = np.random.default_rng(1)
    x_ee = rng.normal(size=(3, 3))
    x_c = rng.normal(size=3)
    F = rng.normal(size=18)
    w = stacked_contact_map(x_ee, x_c) @ F
    f = sum(F[6 * i:6 * i + 3] for i in range(3))
    tau = sum(F[6 * i + 3:6 * i + 6] + np.cross(x_ee[i] - x_c, F[6 * i:6 * i + 3]) for i in range(3))
    np.testing.assert_allclose(w, np.concatenate([f, tau]), atol=1e-12)


def test_block_weights_equal_diagonal_weights():
    rng = np.random.default_rng(4)
    p = two_feet_problem(rng, disturbance=1.5)
    qp = WrenchDistributionQP(2, [11, 11], 25)
    qp.update(**p)
    F_diag = qp.solve().F
    blocks = np.stack([np.diag(p["weights"][6 * i:6 * i + 6]) for i in range(2)])
    qp.update(**{**p, "weights": blocks, "Q_c": np.diag(p["Q_c"])})
    np.testing.assert_allclose(qp.solve().F, F_diag, rtol=1e-9, atol=1e-8)


def test_update_does_not_allocate_arrays():
    rng = np.random.default_rng(6)
    A_loc, b_loc = rect_contact_rows()
    x_ee = np.array([[0.0, 0.1, 0.0], [0.0, -0.1, 0.0], [0.35, 0.25, 1.0], [0.35, -0.25, 1.0]])
    args = dict(AdT=stacked_contact_map(x_ee, [0.0, 0.0, 0.9]), F_c_des=MG * G0 / 9.81,
                F_ref=np.tile([0.0, 0.0, MG / 4, 0.0, 0.0, 0.0], 4), weights=np.ones(24),
                Q_c=np.full(6, 1e4), A_contact=np.vstack([A_loc] * 4),
                b_contact=np.tile(b_loc, 4), support=np.ones(4, bool),
                JT=rng.normal(0, 0.3, (25, 24)), tau_max=np.full(25, 150.0))
    qp = WrenchDistributionQP(4, [11] * 4, 25)
    qp.update(**args)
    qp.solve()
    qp.update(**args)
    tracemalloc.start()
    qp.update(**args)
    current, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    # H is 4.6 kB, A 13 kB, J'^T 4.8 kB: none of them is rebuilt; what remains
    # are numpy's small reduction buffers and Python view objects.
    assert peak < 4096
    assert current < 1024


# --------------------------------------------------------------------------
# Point contacts (3.44): equalities as two-sided rows
# --------------------------------------------------------------------------
def _multi_contact_problems(n, seed=0):
    """Two feet (3.42) and two hands (3.44) pressing on a wall, random geometry/targets."""
    from wbc_bench.wbc.contacts import PointContact, RectangularContact
    from wbc_bench.wbc.spatial import exp_so3

    rng = np.random.default_rng(seed)
    cms = [RectangularContact(*FOOT_PX, *FOOT_PY, MU, 20.0)] * 2 + [PointContact(10.0)] * 2
    rows = [c.n_qp_rows for c in cms]
    off = np.r_[0, np.cumsum(rows)]
    for _ in range(n):
        x_c = np.array([0, 0, 0.9]) + rng.normal(0, 0.03, 3)
        P = np.array([[0, 0.1, 0], [0, -0.1, 0], [0.4, 0.3, 1.0], [0.4, -0.3, 1.0]]) + rng.normal(0, 0.02, (4, 3))
        Rs = [exp_so3(rng.normal(0, 0.05, 3)) for _ in range(4)]
        Rs[2] = exp_so3([0, -np.pi / 2, 0]) @ Rs[2]  # palm normal -x: pushing on a wall
        Rs[3] = exp_so3([0, -np.pi / 2, 0]) @ Rs[3]
        A, lb, ub = np.zeros((off[-1], 6)), np.zeros(off[-1]), np.zeros(off[-1])
        for i, (c, R) in enumerate(zip(cms, Rs)):
            c.world_qp_rows(R, A[off[i]:off[i + 1]], lb[off[i]:off[i + 1]], ub[off[i]:off[i + 1]])
        F_des = np.r_[0, 0, MG, 0, 0, 0] + rng.normal(0, [20, 20, 20, 5, 5, 5])
        yield dict(cms=cms, rows=rows, Rs=Rs, AdT=stacked_contact_map(P, x_c), F_des=F_des, A=A, lb=lb, ub=ub,
                   JT=rng.normal(0, 0.3, (25, 24)))


@pytest.mark.parametrize("backend", EXACT_BACKENDS)
def test_point_contact_problems_never_fall_back(backend):
    """Why two-sided rows: with the equalities of (3.44) as pairs of opposite inequalities,
    daqp (primal_tol 1e-9) fails on 18 % and quadprog on 98 % of these problems. As two-sided
    rows (equalities) every one is solved and satisfies the one-sided model rows."""
    qp = None
    W = np.tile(np.r_[np.full(3, 1e-3), np.full(3, 1e-2)], 4)
    for p in _multi_contact_problems(60):
        if qp is None:
            qp = WrenchDistributionQP(4, p["rows"], 25, solver=backend)
        qp.update(p["AdT"], p["F_des"], np.zeros(24), W, np.full(6, 1e3), p["A"], p["ub"], np.ones(4, bool),
                  p["JT"], np.full(25, 300.0), lb_contact=p["lb"])
        sol = qp.solve()
        assert sol.status is QPStatus.OPTIMAL, sol.backend_status
        F = sol.F.reshape(4, 6)
        for c, R, Fi in zip(p["cms"], p["Rs"], F):
            local = np.r_[R.T @ Fi[:3], R.T @ Fi[3:]]
            assert c.contains(local, tol=1e-6)
        assert np.abs(p["JT"] @ sol.F).max() <= 300.0 + 1e-6
    assert qp.n_fallbacks == 0


def test_list_form_update_drops_the_lower_bounds_of_a_stacked_one():
    """A stacked update with two-sided rows (lb_contact), then a list-form update (one-sided
    A_i F_i <= b_i, 6.111) with the hands switched to interaction (b_i -> inf, 6.7.2): no
    lower bound of the first update survives (the list branch must drop them too)."""
    p = next(_multi_contact_problems(1))
    qp = WrenchDistributionQP(4, p["rows"], 25)
    W = np.tile(np.r_[np.full(3, 1e-3), np.full(3, 1e-2)], 4)
    args = (p["AdT"], p["F_des"], np.zeros(24), W, np.full(6, 1e3))
    qp.update(*args, p["A"], p["ub"], np.ones(4, bool), p["JT"], np.full(25, 300.0), lb_contact=p["lb"])
    assert np.isfinite(qp.lb[: len(p["lb"])]).any()
    off = np.r_[0, np.cumsum(p["rows"])]
    A_list = [p["A"][off[i]:off[i + 1]] for i in range(4)]
    b_list = [p["ub"][off[i]:off[i + 1]] for i in range(4)]
    qp.update(*args, A_list, b_list, np.array([True, True, False, False]), p["JT"], np.full(25, 300.0))
    assert np.all(qp.lb[: len(p["lb"])] == -np.inf)
    assert np.all(qp.ub[off[2]:off[4]] == np.inf)
    assert qp.solve().status is QPStatus.OPTIMAL


def test_two_sided_rows_are_the_same_polyhedron():
    """world_qp_rows (lb <= A F <= ub) and world_rows (A F <= b) accept the same wrenches."""
    from wbc_bench.wbc.contacts import PointContact, RectangularContact
    from wbc_bench.wbc.spatial import exp_so3

    rng = np.random.default_rng(5)
    for c in (PointContact(10.0), RectangularContact(*FOOT_PX, *FOOT_PY, MU, 20.0)):
        R = exp_so3(rng.normal(0, 0.5, 3))
        A1, b1 = c.world_rows(R)
        m = c.n_qp_rows
        A2, lb2, ub2 = np.zeros((m, 6)), np.zeros(m), np.zeros(m)
        c.world_qp_rows(R, A2, lb2, ub2)
        for _ in range(200):
            F = rng.normal(0, 30, 6)
            if rng.random() < 0.5:  # points on the equality set of the point contact
                loc = np.zeros(6)
                loc[2] = rng.uniform(-20, 60)
                F = np.r_[R @ loc[:3], R @ loc[3:]] if isinstance(c, PointContact) else F
            in1 = bool(np.all(A1 @ F <= b1 + 1e-9))
            y = A2 @ F
            in2 = bool(np.all(y <= ub2 + 1e-9) and np.all(y >= lb2 - 1e-9))
            assert in1 == in2
