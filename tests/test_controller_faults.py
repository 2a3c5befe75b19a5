"""Controller failures are counted, not swallowed and not fatal (issue [I] item 5): a cQP
that fails before it has any optimal solution (least-squares fallback), a null-space
projection whose inertia is not positive definite, a contact change that leaves the base
estimation nothing to anchor on. Each shows in ``diagnostics`` and as a PI."""

import gymnasium as gym
import numpy as np

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.scoring.evaluate import controller_pis


def _standing(ticks=20, **kw):
    env = gym.make("wbc_bench/Stand-v0", **kw)
    pol = make_policy("mcb", env)
    obs, _ = env.reset(seed=0)
    pol.reset()
    for _ in range(ticks):
        obs, _, term, _, _ = env.step(pol(obs))
        assert not term
    return env, pol, obs


def test_least_squares_fallbacks_are_counted_apart():
    """Failed solves before the first optimal one use the unconstrained least-squares
    wrenches (no contact model, no torque limit): counted in ``n_ls_fallbacks`` as well as
    ``n_fallbacks``; a later failure reuses the last optimal solution (``n_fallbacks`` only)."""
    env, pol, obs = _standing(ticks=0)
    solve = pol.qp.backend.solve
    pol.qp.backend.solve = lambda: (None, False)  # the backend fails
    for _ in range(3):
        obs, *_ = env.step(pol(obs))
    d = pol.diagnostics
    assert (d["n_fallbacks"], d["n_ls_fallbacks"]) == (3, 3)
    F_ls = d["F_opt"].copy()
    assert np.isfinite(F_ls).all()
    pol.qp.backend.solve = solve
    obs, *_ = env.step(pol(obs))
    assert d["qp_ok"] and (d["n_fallbacks"], d["n_ls_fallbacks"]) == (3, 3)
    F_opt = d["F_opt"].copy()
    pol.qp.backend.solve = lambda: (None, False)
    obs, *_ = env.step(pol(obs))
    assert (d["n_fallbacks"], d["n_ls_fallbacks"]) == (4, 3)
    np.testing.assert_array_equal(d["F_opt"], F_opt)  # the last optimal solution
    pis = controller_pis(pol)
    assert pis["qp_fallback_ticks"] == 4.0 and pis["qp_ls_fallback_ticks"] == 3.0


def test_a_failed_null_space_projection_drops_the_posture_torque_and_is_counted():
    """With Lambda of (6.32) made indefinite the tick's torque is -J'^T F (6.17) alone,
    the episode goes on and ``null_space_fallbacks`` counts the ticks."""
    env, pol, obs = _standing()
    pol.gains.null_damping = -1e9  # Lambda = J' M^-1 J'^T - 1e9 I: not positive definite
    a = pol(obs)
    d = pol.diagnostics
    assert d["null_space_fallbacks"] == 1
    tau = -pol._JT @ d["F_opt"].ravel()
    np.testing.assert_allclose(a, np.clip(tau[pol.act] / pol.tau_max, -1, 1), rtol=1e-12, atol=1e-12)
    for _ in range(5):
        obs, _, term, _, _ = env.step(pol(obs))
    assert d["null_space_fallbacks"] == 6 and not term
    assert controller_pis(pol)["null_space_fallback_ticks"] == 6.0


def test_releasing_every_sole_is_an_estimator_fault_not_a_crash():
    """Table 5.1 anchors the base estimation on supporting soles (else knee pads): once
    both feet are being released none is left; the estimator keeps its anchors and the
    fault is counted with its reason."""
    env, pol, obs = _standing()
    pol.start_transition("left_foot", "interaction")
    assert pol.diagnostics["estimator_faults"] == 0
    pol.start_transition("right_foot", "interaction")
    d = pol.diagnostics
    assert d["estimator_faults"] == 1 and "sole or knee pad" in d["estimator_fault"]
    assert set(pol.estimator.weights) == {"right_foot"}  # the last anchors stay
    obs, *_ = env.step(pol(obs))
    assert controller_pis(pol)["estimator_faults"] == 1.0
