"""CompliantMat-v0: the foam model (why tiles, calibration), the ladder's outcomes, E3."""

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.envs.compliant_mat import CompliantMatEnv, FoamBed, bed_margins, shear_parameter, static_sink
from wbc_bench.ladders import load_ladder
from wbc_bench.robots.toro_like import FOOT_LENGTH, FOOT_WIDTH
from helpers import run_policy

G = 9.81


def _episode(policy, seconds=None, seed=0, **kwargs):
    if seconds is not None:
        kwargs["episode_seconds"] = seconds
    log = []
    term, info = run_policy("wbc_bench/CompliantMat-v0", policy, seed=seed, log=log, **kwargs)
    return term, info, log


def _soft_plane_sink(load_kg, solref=(0.05, 1.0)):
    xml = f"""<mujoco><option timestep="0.001" integrator="implicitfast"/><worldbody>
      <geom type="plane" size="2 2 .1" solref="{solref[0]} {solref[1]}" solimp="0.0 0.95 0.05" priority="2"/>
      <body name="b" pos="0 0 0.016"><freejoint/>
        <geom type="box" size="{FOOT_LENGTH / 2} {FOOT_WIDTH / 2} 0.015" mass="{load_kg}"/></body>
    </worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    for _ in range(3000):
        mujoco.mj_step(m, d)
    return 0.015 - d.qpos[2]


def test_soft_contact_sink_is_load_independent():
    """Why the mat is a tile bed: a MuJoCo soft contact sinks by the same depth under any
    load (its softness is in acceleration units), a foam sinks in proportion to the load."""
    soft = [_soft_plane_sink(m) for m in (2.0, 20.0, 76.0)]
    assert max(soft) - min(soft) < 1e-4  # 22.6 mm for 2, 20 and 76 kg alike
    assert soft[0] == pytest.approx(0.0226, abs=1e-3)
    tiles = [static_sink(m) for m in (5.0, 10.0, 20.0)]
    # nearly linear (1.92-1.94: the edge tiles' spheres join as the sole sinks deeper)
    assert tiles[1] / tiles[0] == pytest.approx(2.0, rel=0.05)
    assert tiles[2] / tiles[1] == pytest.approx(2.0, rel=0.05)


def test_mat_calibration_static_sink():
    """Documented calibration at the default foam (Pasternak bed, E = 70 kPa, nu = 0.2, h =
    0.24 m): a rigid foot-sized 20 kg block sinks 0.77 cm, a half-robot load (38.2 kg)
    1.44 cm, matching the bed's static model (1.39 cm); the Winkler bed of the same foam
    (no shear) would sink 3.6x as far — the shear layer spreads the load beyond the sole."""
    assert static_sink(20.0) == pytest.approx(0.0077, abs=0.0003)
    s_half = static_sink(76.4 / 2)
    assert s_half == pytest.approx(0.0144, abs=0.0005)
    a = 0.025
    mx, my = bed_margins(0.24, 0.2)
    nx, ny = math.ceil((FOOT_LENGTH + 2 * mx) / a), math.ceil((FOOT_WIDTH + 2 * my) / a)
    bed = FoamBed("b", (0.0, 0.0), nx, ny, a, 0.24, 70e3, 15e3, 0.24, 1.0, shear=shear_parameter(70e3, 0.24, 0.2))
    s_model, _ = bed.level_sole_state(np.zeros(2), (FOOT_LENGTH / 2, FOOT_WIDTH / 2), 76.4 / 2 * G)
    assert s_half == pytest.approx(s_model, rel=0.1)
    winkler = FoamBed("w", (0.0, 0.0), nx, ny, a, 0.24, 70e3, 15e3, 0.24, 1.0)
    s_w, _ = winkler.level_sole_state(np.zeros(2), (FOOT_LENGTH / 2, FOOT_WIDTH / 2), 76.4 / 2 * G)
    assert 3.0 < s_w / s_model < 4.5


def test_level_soles_state_is_a_static_equilibrium():
    """The pre-compression of the reset (two soles on one Pasternak bed, unequal loads):
    the tiles that carry a sole sum to its load, free tiles carry no net force, no tile
    pulls on a sole; on a Winkler bed (no shear) the column forces sum to the load too."""
    bed = FoamBed("b", (0.0, 0.0), 27, 31, 0.025, 0.24, 70e3, 15e3, 0.24, 1.0, shear=shear_parameter(70e3, 0.24, 0.2))
    rects = [(np.array([0.025, 0.1]), (FOOT_LENGTH / 2, FOOT_WIDTH / 2)),
             (np.array([0.025, -0.1]), (FOOT_LENGTH / 2, FOOT_WIDTH / 2))]
    loads = [300.0, 450.0]
    s, q = bed.level_soles_state(rects, loads)
    w = -q
    f = bed.stiffness_matrix() @ w
    for (c, h), load, s_k in zip(rects, loads, s):
        drop = bed._edge_drop(c, h)
        carry = ~np.isnan(drop) & (f > 1e-9)
        assert f[carry].sum() == pytest.approx(load, rel=1e-9)
        assert np.allclose(w[carry], s_k - drop[carry], atol=1e-12)  # they follow the sole
    under = np.zeros(bed.n, dtype=bool)
    for c, h in rects:
        under |= ~np.isnan(bed._edge_drop(c, h))
    assert np.abs(f[~under]).max() < 1e-9 * max(loads)  # free tiles: in equilibrium
    assert f.min() > -1e-9 and s[1] > s[0] > 0.0
    winkler = FoamBed("w", (0.0, 0.0), 15, 8, 0.025, 0.24, 250e3, 15e3, 0.24, 1.0)
    s_w, q_w = winkler.level_sole_state(np.zeros(2), (FOOT_LENGTH / 2, FOOT_WIDTH / 2), 375.0)
    assert winkler.k * (-q_w).sum() == pytest.approx(375.0, rel=1e-9)


def test_shear_layer_stiffens_a_soles_roll_more_than_its_sink():
    """The Pasternak bed's point (module docstring): at the same static sink, a narrow
    sole's roll stiffness is several times the Winkler bed's (``FoamBed.sole_stiffness``,
    a rigid 21 x 9.5 cm sole; measured 4.4x in roll and 2x in pitch per unit vertical
    stiffness); the Winkler bed's values are the closed form k n, (E/h) a^2 sum y^2."""
    a, h = 0.025, 0.24
    sole = (np.zeros(2), (FOOT_LENGTH / 2, FOOT_WIDTH / 2))
    winkler = FoamBed("w", (0.0, 0.0), 23, 19, a, h, 250e3, 15e3, h, 1.0)
    pasternak = FoamBed("p", (0.0, 0.0), 23, 19, a, h, 70e3, 15e3, h, 1.0, shear=shear_parameter(70e3, h, 0.2))
    kv_w, kr_w, kp_w = winkler.sole_stiffness(*sole)
    kv_p, kr_p, kp_p = pasternak.sole_stiffness(*sole)
    under = (np.abs(winkler.xy[:, 0]) < FOOT_LENGTH / 2) & (np.abs(winkler.xy[:, 1]) < FOOT_WIDTH / 2)
    assert kv_w == pytest.approx(winkler.k * under.sum(), rel=1e-9)
    assert kr_w == pytest.approx(winkler.k * (winkler.xy[under, 1] ** 2).sum(), rel=1e-9)
    assert kr_p / kv_p > 4.0 * kr_w / kv_w
    assert kp_p / kv_p > 1.8 * kp_w / kv_w


def test_standing_robot_sinks_documented_depth():
    """The standing robot (MCB) sinks 1.8 cm (documented; the required range is 1-4 cm)."""
    term, info, log = _episode("mcb", seconds=2.0)
    assert not term
    sink = np.mean([i["mat_sink"] for i in log[-500:]], axis=0)
    assert np.all((sink > 0.01) & (sink < 0.04))
    assert sink.mean() == pytest.approx(0.018, abs=0.003)
    # feet tilt locally: the sole normals deviate from the vertical by a few degrees
    assert 0.5 < np.degrees(info["foot_tilt"].max()) < 10.0


def test_foot_tilts_locally_like_a_winkler_bed():
    """A torque on a foot-sized block tilts it by tau / k_rot, k_rot = (E/h) b L^3 / 12."""
    spec = mujoco.MjSpec()
    spec.option.timestep = 0.001
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    E, h, tau = 250e3, 0.24, 5.0
    bed = FoamBed("b", (0.0, 0.0), 15, 8, 0.025, h, E, 15e3, h, 1.0)
    bed.add_to(spec, ("block",))
    b = spec.worldbody.add_body(name="block", pos=[0, 0, h + 0.015])
    b.add_freejoint()
    b.add_geom(name="block", type=mujoco.mjtGeom.mjGEOM_BOX, size=[FOOT_LENGTH / 2, FOOT_WIDTH / 2, 0.015],
               mass=38.2)
    m = spec.compile()
    d = mujoco.MjData(m)
    bid = m.body("block").id
    for _ in range(3000):
        d.xfrc_applied[bid, 4] = tau
        mujoco.mj_step(m, d)
    R = d.xmat[bid].reshape(3, 3)
    tilt = math.atan2(R[0, 2], R[2, 2])
    # the bed's tiles under the sole: 9 x 4 tiles of 2.5 cm (their centres span 20 cm x 7.5 cm)
    k_rot = E / h * FOOT_WIDTH * FOOT_LENGTH**3 / 12
    assert tilt == pytest.approx(tau / k_rot, rel=0.25)
    # the four contact points of a soft plane would tilt it by < 0.5 deg under this torque
    assert math.degrees(tilt) > 2.0


def test_kwargs_are_validated():
    with pytest.raises(ValueError, match="stiffness=5.*kPa"):
        CompliantMatEnv(stiffness=5.0)
    with pytest.raises(ValueError, match="variant='right_foot'"):
        CompliantMatEnv(variant="right_foot")
    with pytest.raises(ValueError, match="tile_size"):
        CompliantMatEnv(tile_size=0.05)
    with pytest.raises(ValueError, match="kick_time"):
        CompliantMatEnv(kick_impulse=5.0, kick_time=20.0, episode_seconds=5.0)
    with pytest.raises(ValueError, match="bottom out"):
        CompliantMatEnv(stiffness=20.0, thickness=0.04, shear=False)
    with pytest.raises(ValueError, match="poisson_ratio"):
        CompliantMatEnv(poisson_ratio=0.5)
    with pytest.raises(TypeError, match="shear"):
        CompliantMatEnv(shear=1)


def test_stance_width_widens_the_stance_with_level_soles_and_mcb_stands():
    """``stance_width``: both hips abducted, soles level, sole sites the width apart, the
    tile patch under both soles; MCB stands on it (CoM centred between the feet, over
    the soles' middle: x 1.3 cm measured, as in the default stance)."""
    env = CompliantMatEnv(stance_width=0.3, episode_seconds=1.5)
    env.reset(seed=0)
    soles = env.data.site_xpos[env._soles]
    R = env.data.site_xmat[env._soles].reshape(-1, 3, 3)
    assert soles[0, 1] - soles[1, 1] == pytest.approx(0.3, abs=0.01)  # settled on the foam
    assert np.degrees(np.arccos(R[:, 2, 2])).max() < 1.0
    y = env.bed.xy[:, 1]
    assert y.max() > 0.15 + FOOT_WIDTH / 2 and y.min() < -0.15 - FOOT_WIDTH / 2
    term, info, _ = _episode("mcb", seconds=1.5, stance_width=0.3)
    cx, cy = info["com_pos"][:2]
    assert not term and abs(cy) < 0.005 and 0.0 < cx < 0.03
    with pytest.raises(ValueError, match="stance_width"):
        CompliantMatEnv(stance_width=0.5)


def _foot_roll_ptp_deg(seconds: float = 4.0, **kwargs) -> float:
    """Peak-to-peak roll of the left sole (deg) under MCB after the first second."""
    env = gym.make("wbc_bench/CompliantMat-v0", episode_seconds=seconds, **kwargs)
    u = env.unwrapped
    pol = make_policy("mcb", env)
    obs, _ = env.reset(seed=0)
    pol.reset()
    roll = []
    for _ in range(u.max_steps):
        obs, _, term, _, info = env.step(pol(obs))
        assert not term
        if info["time"] > 1.0:
            z = u.data.site_xmat[u._soles[0]].reshape(3, 3)[:, 2]
            roll.append(math.degrees(math.atan2(-z[1], z[2])))
    return float(np.ptp(roll))


@pytest.mark.slow
def test_mcb_feet_stay_level_on_the_default_foam_even_without_joint_friction():
    """MCB on both feet on the default (Pasternak) foam: the soles roll by 0.55 deg
    peak-to-peak (measured; 1.2 deg without joint friction)."""
    assert _foot_roll_ptp_deg() < 1.5
    assert _foot_roll_ptp_deg(joint_friction_scale=0.0) < 2.5


@pytest.mark.slow
def test_mcb_foot_roll_mode_of_the_winkler_bed():
    """Why the shear layer: on a Winkler bed (``shear=False``, 250 kPa, the same static
    sink) MCB's feet have a 2.4 Hz roll mode that is unstable without
    joint friction (measured +-20 deg) and damped by a stiffer eta = 50 kPa s (0.02 deg);
    with the default 0.3 Nm ankle friction it is a 2.8 deg stick-slip limit cycle."""
    winkler = dict(shear=False, stiffness=250.0)
    assert _foot_roll_ptp_deg(joint_friction_scale=0.0, **winkler) > 10.0
    assert _foot_roll_ptp_deg(joint_friction_scale=0.0, damping=50.0, **winkler) < 0.5
    assert _foot_roll_ptp_deg(**winkler) > 1.5


def test_left_foot_variant_has_a_level_pedestal_and_info():
    env = CompliantMatEnv(variant="left_foot")
    obs, info = env.reset(seed=0)
    ped = env.model.geom("pedestal")
    top = ped.pos[2] + ped.size[2]
    assert top == pytest.approx(env.stance_origin[2], abs=1e-9)  # right sole on the pedestal, level
    assert env.bed.touch.sum() == 15 * 8  # only tiles around the left foot touch it
    # the bed ends with the mats, between the feet (at the contact region's edge)
    assert env.bed.xy[:, 1].min() > -0.01 and env.bed.n > 2 * 15 * 8
    for k in ("mat_sink", "foot_tilt", "mat_max_compression", "kick_force", "mat_stiffness", "mat_thickness"):
        assert k in info


def test_kick_force_in_info():
    env = CompliantMatEnv(kick_impulse=6.0, kick_time=0.01, kick_duration=0.05, episode_seconds=1.0)
    env.reset(seed=0)
    forces = []
    for _ in range(80):
        *_, info = env.step(np.zeros(25))
        forces.append(info["kick_force"].copy())
    F = np.array(forces)
    assert F[:, 1].min() == pytest.approx(-120.0)  # 6 N s / 0.05 s, towards -y (from the left)
    assert F[:, 1].sum() * 1e-3 == pytest.approx(-6.0, abs=1e-9)


@pytest.mark.parametrize("start, duration", [(1.0, 0.1), (1.0, 0.05), (0.5, 0.1), (0.0105, 0.05)])
def test_kick_delivers_its_impulse_exactly(start, duration):
    """The kick's physics steps sum to the commanded impulse at any start (the ladders'
    t = 1 s included: comparing the accumulated data.time counted a 101st step there)."""
    from wbc_bench.envs.compliant_mat import TorsoKick

    kick, dt = TorsoKick(10.0, start, duration), 1e-3
    t, J = 0.0, 0.0
    for _ in range(int((start + duration) / dt) + 5):
        J += kick.force(t, dt)[1] * dt
        t += dt  # accumulates rounding like MjData.time
    assert J == pytest.approx(-10.0, abs=1e-9)


def test_pd_hold_falls_where_mcb_survives_the_default_level():
    lad = load_ladder("compliant_mat")
    kw = lad.env_kwargs(lad.default_level)
    term_pd, info_pd, _ = _episode("pd_hold", **kw)
    assert term_pd and info_pd["time"] < 3.0
    term, info, _ = _episode("mcb", **kw)
    assert not term and info["time"] == pytest.approx(kw["episode_seconds"])


@pytest.mark.slow
def test_mcb_fails_at_the_hardest_level():
    lad = load_ladder("compliant_mat")
    term, info, _ = _episode("mcb", **lad.env_kwargs(-1))
    assert term


@pytest.mark.slow
def test_e3_kick_from_the_left_is_survived_with_large_cop_excursions():
    """E3: MCB survives the kick from the left; the left foot unloads to about f_min
    (commanded: exactly f_min = 50 N); the commanded CoPs sweep most of the 21 cm sole,
    the measured ones (dynamic, on the foam) a quarter to a half of it."""
    from wbc_bench.experiments.thesis import run_e3

    r = run_e3()
    assert r.survived
    v = {q: m for q, _, m, _ in r.rows}
    assert v["left foot: min f_z (measured)"] < 100.0  # from ~375 N at rest
    assert v["left foot: min f_z (commanded)"] == pytest.approx(50.0, abs=2.0)
    cmd = max(v["left foot: commanded CoP range along the foot"], v["right foot: commanded CoP range along the foot"])
    assert cmd > 0.7 * 100 * FOOT_LENGTH
    meas = max(v["left foot: measured CoP range along the foot"], v["right foot: measured CoP range along the foot"])
    assert meas > 0.25 * 100 * FOOT_LENGTH


@pytest.mark.parametrize("variant", ["both_feet", "left_foot"])
def test_a_sole_off_the_colliding_patch_is_a_fall(variant):
    """Only the tiles within 8 / 5 cm of the soles collide: a sole with a corner beyond
    them has left the simulated mat (it would drop to the floor) and the step ends as a
    fall; inside the margin it has not."""
    import mujoco

    env = CompliantMatEnv(variant=variant, episode_seconds=1.0)
    _, info = env.reset(seed=0)
    assert info["foot_off_mat"] is False
    m, d = env.model, env.data
    r = m.jnt_qposadr[m.joint("root").id]
    q0 = d.qpos.copy()
    for dx, off in ((0.05, False), (-0.05, False), (0.12, True), (-0.12, True)):
        d.qpos[:] = q0
        d.qpos[r] += dx  # the whole robot shifted fore/aft
        mujoco.mj_forward(m, d)
        assert env._foot_off_mat() is off, dx
    d.qpos[:] = q0
    d.qpos[r] += 0.12
    mujoco.mj_forward(m, d)
    *_, term, _, info = env.step(np.zeros(25))
    assert term and info["fallen"] and info["foot_off_mat"]
