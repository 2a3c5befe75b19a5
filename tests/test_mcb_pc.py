"""MCB-PC (thesis 6.4): passivity control on movable/deformable ground."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy


def _stand_energy(policy: str):
    env = gym.make("wbc_bench/Stand-v0", episode_seconds=3.0)
    pol = make_policy(policy, env)
    obs, _ = env.reset(seed=0)
    pol.reset()
    E = 0.0
    term = trunc = False
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(pol(obs))
        E += info["energy_in"]
    assert not term
    return pol, E


def test_on_rigid_ground_behaves_like_mcb():
    """Rigid ground: v_sup ~ 0, so P_GM ~ 0: MCB-PC stands like MCB, setpoints barely move
    (< 2 mm, from the soft contacts' micro-motion) and the controller transfers no more
    energy than MCB (measured over 3 s: MCB 0.10 J, the compliances settling after the
    reset; MCB-PC 0.06 J)."""
    pol, E = _stand_energy("mcb_pc")
    _, E_mcb = _stand_energy("mcb")
    assert np.linalg.norm(pol.diagnostics["setpoint_offset"][:3]) < 0.002
    assert E <= E_mcb + 0.01  # J
    assert abs(E) < 0.2  # J


def test_group_motion_step_follows_the_tank_law():
    """The per-DoF law of (6.91)-(6.93) in its discrete form (``_group_motion_step``), one
    DoF per case, with one support whose contact map is the identity (so vbar = v_sup and
    F_res = F_prev - d v_prev): a tank with energy absorbs P dt (6.92) and saturates at
    T_max; an empty tank with P > 0 rides with s = min(1, P / (d vbar^2)) of vbar, for
    which P_GM = P - s d vbar^2 = 0 when s < 1 (the sliding mode on P_GM = 0); an empty
    tank that drains moves the setpoint back while that undoes the offset, else refills."""
    from wbc_bench.controllers.mcb_pc import _group_motion_step

    dt = 1e-3
    d = np.full(6, 500.0)
    vbar_in = np.array([0.01, 0.02, 0.01, 0.01, 0.02, 0.02])
    q = d * vbar_in ** 2  # d vbar^2 per DoF
    # P = -vbar F_res: choose F_res for the wanted P per DoF
    P_want = np.array([-2.0, 3.0, 0.5 * q[2], 2.0 * q[3], -1.0, -1.0])
    F_prev = -P_want / vbar_in
    tanks = np.array([1.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    tank_max = np.full(6, 1.0)
    offset = np.array([0.0, 0.0, 0.0, 0.0, -0.01, 0.01])  # DoF 4: moving back undoes it
    vbar, P, v_cd = np.empty(6), np.empty(6), np.empty(6)
    sigma, riding = _group_motion_step(np.eye(6), np.ones(6), np.array([True]), vbar_in.copy(), F_prev, np.zeros(6),
                                       d, False, 1.0, True, 76.4, tanks, tank_max, offset, dt, vbar, P, v_cd)
    np.testing.assert_allclose(vbar, vbar_in, rtol=1e-12)
    np.testing.assert_allclose(P, P_want, rtol=1e-12)
    assert sigma == 1.0 and riding
    np.testing.assert_allclose(tanks, [1.0, 1.0 - 3.0 * dt, 0.0, 0.0, 0.0, 1.0 * dt], rtol=1e-12)
    np.testing.assert_allclose(v_cd, [0.0, 0.0, 0.5 * vbar_in[2], vbar_in[3], vbar_in[4], 0.0], rtol=1e-12)
    assert abs(P[2] - (v_cd[2] / vbar_in[2]) * q[2]) < 1e-12  # riding makes P_GM = 0


@pytest.mark.parametrize("f_cpl_z, rides", [(10.0, True), (-10.0, False)])
def test_group_motion_step_gravity_switching_uses_the_previous_sigma(f_cpl_z, rides):
    """(6.81), (6.82): the decision uses P_GM^cpl = -vbar^T F_cpl with F_cpl = F_res -
    sigma_g m g0 and the sigma_g the previous cQP ran with (its wrench is F_res). Support
    sinking at 1 cm/s, sigma_prev = 1: P_z = 0.01 F_cpl,z = +-0.1 W, so the z setpoint
    rides only for F_cpl,z > 0 — (with this tick's sigma_g = 0 it would be 0.01
    (m g + F_cpl,z) = 7.6 W and ride either way); this tick's sigma_g is 0 (P_GM^g > 0)."""
    from wbc_bench.controllers.mcb_pc import _group_motion_step

    m = 76.4
    vbar_in = np.array([0.0, 0.0, -0.01, 0.0, 0.0, 0.0])
    F_prev = np.array([0.0, 0.0, m * 9.81 + f_cpl_z, 0.0, 0.0, 0.0])
    vbar, P, v_cd = np.empty(6), np.empty(6), np.empty(6)
    sigma, riding = _group_motion_step(np.eye(6), np.ones(6), np.array([True]), vbar_in.copy(), F_prev, np.zeros(6),
                                       np.full(6, 500.0), True, 1.0, True, m, np.zeros(6), np.zeros(6), np.zeros(6),
                                       1e-3, vbar, P, v_cd)
    assert sigma == 0.0
    assert P[2] == pytest.approx(0.01 * f_cpl_z, rel=1e-9)
    assert riding is rides and bool(v_cd[2] < 0.0) is rides


def test_group_motion_step_scalar_law():
    """(6.91) read literally (``per_dof=False``): one decision on the total P_GM. The same
    vbar and damping as above: with a positive total all six DoFs ride with the fraction
    s = min(1, P_GM / (vbar^T D vbar)) of vbar (then the total P_GM - s vbar^T D vbar = 0,
    the sliding mode), even DoFs whose own P_GM,k < 0; with a negative total the setpoints
    move back with vbar if that decreases |d| (d^T vbar < 0), else they stand; the tanks
    are not touched."""
    from wbc_bench.controllers.mcb_pc import _group_motion_step

    d = np.full(6, 500.0)
    vbar_in = np.array([0.01, 0.02, 0.01, 0.01, 0.02, 0.02])
    q = float(d @ vbar_in ** 2)

    def step(P_want, offset):
        F_prev = -np.asarray(P_want) / vbar_in
        tanks = np.zeros(6)
        vbar, P, v_cd = np.empty(6), np.empty(6), np.empty(6)
        sigma, riding = _group_motion_step(np.eye(6), np.ones(6), np.array([True]), vbar_in.copy(), F_prev,
                                           np.zeros(6), d, False, 1.0, False, 76.4, tanks, np.zeros(6), np.asarray(offset),
                                           1e-3, vbar, P, v_cd)
        assert sigma == 1.0 and np.all(tanks == 0.0)
        np.testing.assert_allclose(P, P_want, rtol=1e-12)
        return riding, v_cd

    P_in = np.array([-0.2, 0.4, -0.1, 0.05, 0.02, 0.03]) * q  # total 0.2 q > 0, some DoFs < 0
    riding, v_cd = step(P_in, np.zeros(6))
    assert riding
    np.testing.assert_allclose(v_cd, 0.2 * vbar_in, rtol=1e-12)
    assert abs(P_in.sum() - float(d @ (v_cd * vbar_in))) < 1e-12  # the total power is cancelled
    riding, v_cd = step(10.0 * np.abs(P_in), np.zeros(6))  # more than full riding cancels: s = 1
    np.testing.assert_allclose(v_cd, vbar_in, rtol=1e-12)
    riding, v_cd = step(-np.abs(P_in), -0.01 * np.sign(vbar_in))  # draining, moving back undoes the offset
    assert riding
    np.testing.assert_allclose(v_cd, vbar_in, rtol=1e-12)
    riding, v_cd = step(-np.abs(P_in), 0.01 * np.sign(vbar_in))  # draining, moving would increase |d|
    assert not riding and np.all(v_cd == 0.0)


def test_tank_arguments_are_validated():
    env = gym.make("wbc_bench/Stand-v0")
    with pytest.raises(ValueError, match="6 entries"):
        make_policy("mcb_pc", env, tank_init=(1.0, 2.0))
    with pytest.raises(ValueError, match=">= 0"):
        make_policy("mcb_pc", env, tank_init=(-1.0,) * 6)
    with pytest.raises(ValueError, match="must not exceed the capacities"):  # not clipped silently
        make_policy("mcb_pc", env, tank_init=(5.0,) * 6, tank_max=(1.0,) * 6)
    with pytest.raises(ValueError, match="passivity_law"):
        make_policy("mcb_pc", env, passivity_law="total")
    with pytest.raises(ValueError, match="no energy tanks"):
        make_policy("mcb_pc", env, passivity_law="scalar", tank_init=(1.0,) * 6, tank_max=(1.0,) * 6)
    assert make_policy("mcb_pc", env).passivity_law == "per_dof"


@pytest.fixture(scope="module")
def e5():
    from wbc_bench.experiments.thesis import run_e5

    return run_e5(sweep=())  # 0.4 s flips (run_e5's docstring: the thesis does not give the speed)


def test_e5_mcb_pc_drains_energy_and_rides_along(e5):
    """E5: on the flipped rocker MCB-PC drains energy (int qdot^T tau dt < 0, thesis -37 J)
    and its setpoints move by about half the foot's vertical amplitude (thesis 2.8 of 5.6 cm:
    the mean support velocity weights both feet equally)."""
    r = e5.trace["results"]
    assert e5.survived
    assert r["MCB-PC"]["E"] < -20.0  # measured -30.1 J (seed 0; seeds 1-3: -27.4 to -28.8 J)
    assert r["MCB-PC"]["E"] < r["MCB"]["E"]
    assert 0.4 < r["MCB-PC"]["setpoint_dz"] / r["MCB-PC"]["foot_dz"] < 0.6
    assert r["MCB"]["setpoint_dz"] == 0.0  # MCB keeps its setpoints


def test_e5_mcb_injects_energy(e5):
    """E5: on the same flips MCB injects energy (thesis +11.4 J on the hardware; measured
    +1.2 J, seeds 1-5 +1.2 to +2.7 J: the sign, not the size). The 0.4 s flips are chosen
    for it (run_e5's docstring): with slow flips (2 s) MCB is dissipative, -1.4 J."""
    assert e5.trace["results"]["MCB"]["E"] > 0.5


# ------------------------------------------------ relative compliance (6.66), (6.67), (6.83)
def test_relative_compliance_on_rigid_ground_stands_and_does_no_work():
    """Rigid ground (Stand-v0): v_sup ~ 0, so the relative compliance of (6.66)/(6.67) has
    nothing to do: MCB-PC with it stands like without (CoM error < 5 mm), its variable
    damper drains >= 0 (6.83), and it does ~no work on the robot after the initial ~30 ms
    in which the robot settles on its soles (measured: -0.099 J in the first 30 ms, |.| <
    1e-4 J afterwards; it drains, never injects)."""
    env = gym.make("wbc_bench/Stand-v0", episode_seconds=3.0)
    pol = make_policy("mcb_pc", env, relative_compliance=True)
    obs, _ = env.reset(seed=0)
    pol.reset()
    term = trunc = False
    E_settled = None
    P_var, P_RM = [], []
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(pol(obs))
        d = pol.diagnostics
        P_var.append(d["P_RM_var"])
        P_RM.append(d["P_RM"])
        if E_settled is None and info["time"] >= 0.5:
            E_settled = d["E_RM_cpl"]
    d = pol.diagnostics
    assert not term
    assert np.linalg.norm(d["com_error"]) < 0.005
    assert min(P_var) >= 0.0 and d["d_RM_var"] >= 0.0
    assert np.all(np.asarray(P_RM) - np.asarray(P_var) <= 1e-9)  # (6.83): compensated every tick
    assert -0.2 < d["E_RM_cpl"] <= 1e-6  # J: dissipative
    assert abs(d["E_RM_cpl"] - E_settled) < 1e-3  # J, from 0.5 s to 3 s
    # the linkage rests at the first tick's relative pose (the reset's joint noise tilts
    # the soles, which then settle flat): a small constant potential is left (measured 5 mJ)
    assert 0.0 <= d["V_RM"] < 0.02  # J


def test_relative_compliance_short_path_equals_the_moving_setpoint_compliance():
    """The relative compliance feeds the isotropic Cartesian compliance the relative twist
    v_RM = v_j - X^T v_r with a fixed setpoint; that must equal (4.10) with the rest pose
    moving rigidly with the root, v_d = (v_r + w_r x (x_d - x_r), w_r) (4.34)."""
    from wbc_bench.wbc.compliance import CartesianCompliance
    from wbc_bench.wbc.spatial import exp_so3

    rng = np.random.default_rng(0)
    cpl = CartesianCompliance(200.0, 10.0, 20.0, 0.5, frame="D")
    for _ in range(20):
        x_r, x_j = rng.normal(size=3), rng.normal(size=3)
        R_r, R_j = exp_so3(rng.normal(size=3)), exp_so3(rng.normal(size=3))
        v_r, v_j = rng.normal(size=6), rng.normal(size=6)
        x_d = x_r + R_r @ rng.normal(scale=0.2, size=3)
        R_d = R_r @ exp_so3(rng.normal(scale=0.3, size=3))
        v_d = np.r_[v_r[:3] + np.cross(v_r[3:], x_d - x_r), v_r[3:]]
        v_rm = v_j - np.r_[v_r[:3] + np.cross(v_r[3:], x_j - x_r), v_r[3:]]
        F_ref, V_ref = cpl.wrench(x_j, R_j, v_j, x_d, R_d, v_d)
        F, V = cpl.wrench(x_j, R_j, v_rm, x_d, R_d)
        np.testing.assert_allclose(F, F_ref, atol=1e-10)
        assert V == pytest.approx(V_ref, abs=1e-12)


def _rocker_flip(relative_compliance: bool) -> dict:
    """One E5 flip (left foot on the rocker, 5.6 cm up and down over 1-3 s); per tick: P_RM
    of the delayed wrench (what (6.83) uses) and of the tick's own wrench (computed after
    the cQP: includes the unit delay's error), the damper's power, the variable damping,
    and the residual of Ad^T E tau_RM (0: internal)."""
    from wbc_bench.controllers.mcb_pc import MCBPC

    class Probe(MCBPC):
        def _control(self, st):
            tau, F = super()._control(st)
            cols = np.r_[0:12]  # both feet support
            AdT = st.AdT_stack[:, cols]
            Qi = 1.0 / self.ees.stack.W[cols]
            Fs = F[cols]
            F_int = Fs - (Qi[:, None] * AdT.T) @ np.linalg.solve((AdT * Qi) @ AdT.T, AdT @ Fs)
            self.diagnostics["P_RM_now"] = -float(st.frame_vel_stack[cols] @ F_int)
            self.diagnostics["internal_residual"] = float(np.abs(st.AdT_stack @ self._F_RM).max())
            return tau, F

    env = gym.make("wbc_bench/Rocker-v0", drive="flip", pivot_offset=-0.30, flip_angle=10.8, flips=1,
                   episode_seconds=3.5)
    pol = Probe(env, relative_compliance=relative_compliance, estimator_weights={"right_foot": 1.0})
    assert pol.ee[:2] == ("left_foot", "right_foot") and tuple(pol.support[:2]) == (True, True)
    obs, _ = env.reset(seed=0)
    pol.reset()
    keys = ("P_RM", "P_RM_now", "P_RM_var", "d_RM_var", "internal_residual")
    rec = {k: [] for k in keys}
    term = trunc = False
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(pol(obs))
        for k in keys:
            rec[k].append(pol.diagnostics.get(k, 0.0))
    out = {k: np.asarray(v) for k, v in rec.items()}
    out["fell"] = term
    out["E"] = {k: pol.diagnostics.get(k) for k in ("E_RM_act", "E_RM_var", "E_RM_cpl")}
    return out


@pytest.fixture(scope="module")
def rocker_rc():
    return {"on": _rocker_flip(True), "off": _rocker_flip(False)}


def test_relative_compliance_passivates_the_relative_motion_on_the_rocker(rocker_rc):
    """Rocker (one E5 flip): the rocker moves one foot relative to the other, so the active
    element injects into the relative motion. (6.83): the variable damping is >= 0 and the
    damper drains exactly the injected power (-v_RM^T D_var v_RM + P_RM = 0 while P_RM > 0,
    D_var = 0 otherwise; measured: 0.25 J drained). Measured with each tick's own wrench
    (the unit delay's error included), the power left in the relative motion is
    dissipative over the flip (-1.1 J) and its positive part is 0.12 J, against 1.0 J of
    positive P_RM without the relative compliance (same flip). The virtual linkage is
    internal: Ad_sup^T E tau_RM = 0, so it leaves the CoM wrench of (6.6) alone."""
    r, off, dt = rocker_rc["on"], rocker_rc["off"], 0.001
    assert not r["fell"] and not off["fell"]
    assert r["d_RM_var"].min() >= 0.0 and r["P_RM_var"].min() >= 0.0
    on = r["P_RM"] > 0.0
    assert on.sum() > 100 and (~on).sum() > 100  # the damper switches (6.83)
    np.testing.assert_allclose(r["P_RM_var"][on], r["P_RM"][on], rtol=1e-9, atol=1e-9)
    assert np.all(r["P_RM_var"][~on] == 0.0)
    assert np.all(r["d_RM_var"][~on] == 0.0)
    assert np.clip(r["P_RM"], 0, None).sum() * dt > 0.1  # J injected into the relative motion
    assert r["E"]["E_RM_var"] == pytest.approx(np.clip(r["P_RM"], 0, None).sum() * dt, rel=1e-9)
    net = r["P_RM_now"] - r["P_RM_var"]
    assert net.sum() * dt < -0.3  # J: the relative motion is passive over the flip
    injected_off = np.clip(off["P_RM_now"], 0, None).sum() * dt
    assert injected_off > 0.5  # J, without the relative compliance
    assert np.clip(net, 0, None).sum() * dt < 0.3 * injected_off
    assert r["internal_residual"].max() < 1e-9


def test_relative_motion_tanks_drain_only_the_dofs_whose_tank_is_empty():
    """(6.94), (6.95) on one E5 rocker flip: six tanks of 0.02 J (one per DoF of the
    virtual link). A tank with energy absorbs its DoF's relative-motion power and that DoF
    is not damped; once it is empty and its DoF injects, the variable damper drains
    exactly that power: the damper's power equals the sum of the injecting DoFs' powers,
    every tank stays in [0, T_max], and the injection first empties a tank and then opens
    its drain (measured: 0.25 J injected over the flip). With no tanks the damper acts on
    the whole relative motion at once (6.83; the test above)."""
    from wbc_bench.controllers.mcb_pc import MCBPC

    env = gym.make("wbc_bench/Rocker-v0", drive="flip", pivot_offset=-0.30, flip_angle=10.8, flips=1,
                   episode_seconds=3.5)
    T0 = 0.02
    pol = MCBPC(env, relative_compliance=True, rm_tank_init=(T0,) * 6, rm_tank_max=(T0,) * 6,
                estimator_weights={"right_foot": 1.0})
    obs, _ = env.reset(seed=0)
    pol.reset()
    tanks, P, P_var, damped = [], [], [], []
    term = trunc = False
    while not (term or trunc):
        obs, _, term, trunc, _ = env.step(pol(obs))
        d = pol.diagnostics
        tanks.append(d["rm_tanks"])
        P.append(d["P_RM_dof"])
        P_var.append(d["P_RM_var"])
        damped.append(pol._rm_damped.copy())
    assert not term
    tanks, P, P_var, damped = map(np.asarray, (tanks, P, P_var, damped))
    assert tanks.min() >= 0.0 and tanks.max() <= T0 + 1e-12
    assert damped.any() and not damped.all()  # some DoF empties, not all of them all the time
    assert np.all(tanks[damped] == 0.0) and np.all(P[damped] > 0.0)
    np.testing.assert_allclose(P_var, np.where(damped, P, 0.0).sum(axis=1), rtol=1e-9, atol=1e-12)
    first = np.argmax(damped.any(axis=1))
    assert first > 0 and tanks[:first].min() >= 0.0  # the tanks absorbed the injection before
    with pytest.raises(ValueError, match="rm_tank"):
        MCBPC(env, relative_compliance=True, rm_tank_init=(T0,) * 6)
    with pytest.raises(ValueError, match="relative_compliance"):
        MCBPC(env, rm_tank_init=(T0,) * 6, rm_tank_max=(T0,) * 6)


# ------------------------------------------------------------- E7 (6.4.5, Fig. 6.12)
@pytest.fixture(scope="module")
def e7():
    """E7 over its first 12 s (with the env's realistic sensor noise, run_e7's default)."""
    from wbc_bench.experiments.thesis import run_e7

    return run_e7(seconds=12.0)


def _row(rep, name):
    return next(m for q, _, m, _ in rep.rows if q.startswith(name))


def test_e7_mcb_pc_equals_mcb_while_the_tanks_have_energy(e7):
    """Thesis 6.4.4: "the MCB-PC controller is identical to the MCB version ... as long as
    the energy tanks are filled". An MCB fed the same observations as the MCB-PC of the
    rollout commands the same torques, bit for bit, until the first tank (y) empties
    (measured: 9934 ticks, difference 0.0); in the second after, they differ (by up to
    0.044 tau_max)."""
    n = e7.trace["n_full"]
    assert n > 5000  # the 0.5 s settling + more than 4.5 s of the experiment (measured 9934)
    assert np.max(e7.trace["da"][:n]) <= 1e-12
    assert _row(e7, "  ... in the 1 s after") > 1e-3


def test_e7_y_tank_empties_first_then_the_com_moves_sideways(e7):
    """E7 in simulation (seed 0, sensor noise 1): the 0.2 J y tank empties first (measured
    9.4 s after the start; thesis 5 s), the x and z tanks last the 12 s. Until a tank is
    empty its setpoint coordinate does not move; once the y tank is empty the CoM setpoint
    rides along sideways (6.93) and the CoM and the feet's combined CoP follow it, the
    same way (1 s later: setpoint 1.0 mm, CoM 1.1 mm, CoP 1.5 mm; thesis: CoM and CoP 1.1
    cm)."""
    tr, T = e7.trace, e7.trace["times"]
    t, off = tr["t"], tr["offset"]
    assert 5.0 < T["y"] < 11.5  # measured 9.4 s
    assert not T["x"] <= T["y"] and not T["z"] <= T["y"]  # NaN: the tank did not empty
    assert np.all(off[t < T["y"], 1] == 0.0)
    assert np.all(off[:, 0] == 0.0) and np.all(off[:, 2] == 0.0)  # x, z tanks never empty
    dy_set = off[np.searchsorted(t, T["y"] + 1.0), 1]
    dy_com, dy_cop = _row(e7, "CoM y shift 1 s"), _row(e7, "CoP y shift 1 s")  # cm
    assert abs(dy_set) > 5e-4
    assert 0.05 < abs(dy_com) < 1.0 and 0.05 < abs(dy_cop) < 1.0  # cm (measured 0.11 / 0.15)
    assert np.sign(dy_com) == np.sign(dy_set) == np.sign(dy_cop)


def test_e7_sideways_shift_stays_small_and_the_robot_stands(e7):
    """Thesis: after the y tank empties "the CoM and the CoP move 1.1 cm to the side.
    However, the stance of the robot is wide enough": the robot stands. Measured: the
    CoM's largest sideways shift 0.17 cm in the 12 s (1.4 cm over 40 s); on the Winkler
    foam (``shear=False``, 250 kPa, ideal sensors) it grows to 3.6 cm and the robot falls
    at 5.8 s."""
    assert e7.survived
    assert _row(e7, "max |CoM y shift|") < 2.2  # cm, 2x the thesis' 1.1 cm


def test_e7_figure_is_written(e7, tmp_path):
    """``scripts/reproduce.py --plot``: E7's figure (thesis Fig. 6.12) is a PNG."""
    from wbc_bench.experiments.thesis import PLOTS

    path = tmp_path / "E7.png"
    PLOTS["E7"](e7, str(path))
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 10_000


@pytest.mark.slow
@pytest.mark.xfail(reason="E7 hardware: the x tank (3 J) empties at 25 s, then the CoM drifts to the front "
                          "until the robot falls; in simulation (sensor noise 1) the x tank still holds energy "
                          "after 40 s and the robot stands: not reproduced", strict=True)
def test_e7_x_tank_empties_and_the_com_drifts_forward():
    from wbc_bench.experiments.thesis import run_e7

    rep = run_e7(seconds=40.0)
    assert rep.trace["times"]["x"] < 40.0


# ------------------------------------------------------------- E6 (6.4.5, Fig. 6.11)
@pytest.fixture(scope="module")
def e6():
    """E6 over 5 s (the thesis runs 20 s; ``scripts/reproduce.py E6``): left foot on the
    mats, right foot on the rigid pedestal, MCB vs MCB-PC (tanks empty), with the env's
    sensor noise (run_e6's default)."""
    from wbc_bench.experiments.thesis import run_e6

    return run_e6(seconds=5.0)


def _assert_stands_bounded(d):
    """An E6 episode stood and its motion did not grow from the first to the last window
    (CoM peak-to-peak by at most 1.5x + 0.5 mm, the mat foot's tilt by 1.5x + 0.2 deg)."""
    assert not d["fell"]
    assert np.all(d["com_ptp_last"] <= 1.5 * d["com_ptp_first"] + 0.05)  # cm
    assert np.all(d["tilt_ptp_last"] <= 1.5 * d["tilt_ptp_first"] + 0.2)  # deg


def test_e6_numbers_are_finite_and_mcb_stands_still(e6):
    """E6 in simulation (seed 0): every measured number is finite; MCB stands and its
    oscillation stays bounded and tiny (measured over 20 s with the sensor noise: CoM
    peak-to-peak 0.84 / 0.46 mm, left foot roll / pitch 0.53 / 0.28 deg, last / first
    window 0.50 / 0.88; with ideal sensors 1.0 / 0.25 mm, 0.03 / 0.01 deg, 0.6)."""
    r = e6.trace["results"]
    for d in r.values():
        for k in ("com_ptp", "com_maxdev", "com_ptp_first", "com_ptp_last", "tilt_ptp", "tilt_ptp_first",
                  "tilt_ptp_last", "com_drift"):
            assert np.all(np.isfinite(d[k])), k
        assert np.isfinite(d["tilt_max"])
    m = r["MCB"]
    _assert_stands_bounded(m)
    assert np.max(m["com_ptp"]) < 0.2 and np.max(m["tilt_ptp"]) < 1.0  # cm, deg (measured 0.05 cm here)


@pytest.mark.xfail(reason="E6 hardware: MCB oscillates with a growing amplitude (2.6 cm, 10 deg) and is "
                          "unstable; in simulation it stands still on the mats (CoM < 0.1 cm, tilt < 0.6 deg "
                          "peak-to-peak with the sensor noise, < 0.1 deg without; decaying): not reproduced, see "
                          "docs/envs.md", strict=True)
def test_e6_mcb_oscillation_grows(e6):
    m = e6.trace["results"]["MCB"]
    assert np.max(m["com_ptp_last"]) > 1.5 * np.max(m["com_ptp_first"])
    assert np.max(m["com_ptp"]) > 1.0  # cm


def test_e6_mcb_pc_survives_the_first_seconds(e6):
    """E6, 5 s: MCB-PC (tanks empty) stands (measured over 20 s: it stands, CoM peak-to-
    peak 0.36 / 0.15 cm x / y with the sensor noise, 3.1 / 2.0 cm with ideal sensors; on
    the Winkler foam with ideal sensors it falls at 13.1 s, and with a per-tick switch
    instead of the sliding-mode discretisation of (6.93) at 3.2 s)."""
    p = e6.trace["results"]["MCB-PC"]
    assert not p["fell"]
    assert np.max(p["com_ptp"]) < 0.6  # cm (measured 0.18 cm in these 5 s)


@pytest.mark.slow
@pytest.mark.xfail(reason="E6 with ideal sensors (sensor_noise=0): MCB-PC (tanks empty) stands the 20 s, but "
                          "its sideways motion and the mat foot's roll grow (CoM y peak-to-peak 0.28 -> 0.85 cm, "
                          "roll 0.35 -> 2.5 deg from the first to the last 5 s); run on, it drifts (setpoint x -3.4 "
                          "/ y +1.6 cm at 20 s) and falls at 29.1 s. With the env's sensor noise (the default of "
                          "run_e6, as on the hardware) it stays bounded: test below", strict=True)
def test_e6_mcb_pc_stays_bounded_for_20_s_with_ideal_sensors():
    from wbc_bench.experiments.thesis import run_e6

    p = run_e6(seconds=20.0, sensor_noise=0.0).trace["results"]["MCB-PC"]
    _assert_stands_bounded(p)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
def test_e6_mcb_pc_with_sensor_noise_stays_bounded(seed):
    """E6 (thesis: MCB-PC stays bounded) with the env's realistic sensor noise, as on the
    hardware and as in E7: MCB-PC with empty tanks stands 20 s on the mats and its motion
    does not grow from the first to the last 5 s (measured: seed 0 CoM x 0.31 -> 0.03 cm,
    stands 40 s; seed 1 0.58 -> 0.05 cm (y) after a ~1 cm wander, stands 30 s)."""
    from wbc_bench.experiments.thesis import _e6_episode

    p = _e6_episode("mcb_pc", 20.0, 2.0, seed, False, {"sensor_noise": 1.0})
    _assert_stands_bounded(p)
    assert np.max(p["com_ptp"]) < 2.0  # cm


@pytest.mark.slow
@pytest.mark.xfail(reason="E6 with (6.91) read literally (passivity_law='scalar', one decision on the total "
                          "P_GM): the weight's P_GM,z dominates the total, a sinking mat foot makes all six DoFs "
                          "ride, the rolling sole's rotation in the mean twist (6.75) carries the CoM sideways "
                          "and the robot falls at 3.0 s (6.0 s with the base from the right foot): not reproduced "
                          "(the default per-DoF law stands 27-29 s)", strict=True)
def test_e6_mcb_pc_scalar_law_stands_on_the_mats():
    from wbc_bench.experiments.thesis import _e6_episode

    assert not _e6_episode("mcb_pc", 5.0, 2.0, 0, False, None, {"passivity_law": "scalar"})["fell"]


@pytest.mark.slow
def test_e6_mcb_pc_falls_on_the_winkler_bed():
    """Why E6 needs the shear layer (``run_e6`` docstring): on the Winkler foam
    (``shear=False``, 250 kPa: a sole's roll stiffness 4.4x below the Pasternak bed's at
    the same sink) MCB-PC with empty tanks rides the rolling mat foot,
    drifts and falls (measured 13.1 s); on the default foam it stands (test above)."""
    from wbc_bench.experiments.thesis import run_e6

    p = run_e6(seconds=14.0, sensor_noise=0.0, shear=False, stiffness=250.0).trace["results"]["MCB-PC"]
    assert p["fell"]


def test_mcb_pc_support_wrench_does_not_chatter():
    """E6 scene (left foot on the default mats), MCB-PC with empty tanks, 0.5-1.5 s: the
    commanded horizontal support force changes smoothly (< 5 N per 1 ms tick on average;
    MCB's by 0.001 N) and the y setpoint does not toggle between riding and standing
    every tick. Before the sliding-mode discretisation of (6.93) (``MCBPC._passivity_control``)
    the unit-delayed test flipped every tick (ride fraction 0.50, 1000 toggles, 52 N per
    tick)."""
    env = gym.make("wbc_bench/CompliantMat-v0", variant="left_foot", episode_seconds=1.5)
    pol = make_policy("mcb_pc", env)
    obs, _ = env.reset(seed=0)
    pol.reset()
    Fy, ride = [], []
    for k in range(1500):
        obs, _, term, _, _ = env.step(pol(obs))
        assert not term
        if k >= 500:
            Fy.append(pol.diagnostics["F_opt"][:2, 1].sum())
            ride.append(bool(pol.v_cd[1] != 0.0))
    toggles = int(np.abs(np.diff(np.asarray(ride, int))).sum())
    assert np.abs(np.diff(Fy)).mean() < 5.0
    assert toggles < 50
