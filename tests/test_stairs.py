"""Stairs-v0 (thesis 9.1.2): scene, the reference contact sequence, and MCB+ climbing."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.plans.contact_sequence import stair_climb_sequence
from wbc_bench.wbc.contacts import RectangularContact
from wbc_bench.controllers import make_policy
from wbc_bench.wbc.feasibility import static_support_polygon


def test_scene_treads_and_rail():
    env = gym.make("wbc_bench/Stairs-v0", step_height=0.08, step_depth=0.25, n_steps=2).unwrapped
    m = env.model
    for k in (1, 2):
        g = m.geom(f"step{k}")
        top = m.geom_pos[g.id][2] + m.geom_size[g.id][2]
        assert top == pytest.approx(0.08 * k)
    assert m.geom("rail").id >= 0
    assert env.first_riser_x == pytest.approx(0.13 + 0.03)
    with pytest.raises(ValueError, match="step_depth"):
        gym.make("wbc_bench/Stairs-v0", step_depth=0.2)


def test_reference_sequence_is_statically_balanced():
    """Every CoM target of a one-foot phase lies in the static support polygon (3.52-3.56)
    of the stance foot; the contact plan alternates feet; swing targets land on treads."""
    env = gym.make("wbc_bench/Stairs-v0", n_steps=2).unwrapped
    env.reset(seed=0)
    seq = env.sequence
    foot = RectangularContact(-0.08, 0.13, -0.045, 0.045, 0.5, 50.0)
    mass = 76.4
    feet = {n: env.data.site_xpos[s].copy() for n, s in env._sole.items()}
    R = np.eye(3)
    for ph in seq.phases:
        free = [n for n, s in ph.support.items() if not s]
        assert len(free) <= 1
        for n, pts in ph.swing.items():
            feet[n] = pts[-1]
        if free and ph.name.startswith(("swing", "land")):
            stance = "left_foot" if free[0] == "right_foot" else "right_foot"
            poly = static_support_polygon([(foot, R, feet[stance])], mass)
            assert poly.margin(ph.com[0:2]) >= 0.01 - 1e-9, ph.name
    land = [ph for ph in seq.phases if ph.name.startswith("land")]
    assert len(land) == 4
    for ph in land:
        (n, pts), = ph.swing.items()
        k = int(ph.name[4])
        assert pts[0][2] == pytest.approx(0.05 * k)
    with pytest.raises(ValueError, match="not statically"):
        stair_climb_sequence(feet, {n: R for n in feet}, env.data.sensordata[env._com_sl], env.first_riser_x,
                             0.05, 0.28, 1, (-0.08, 0.13), foot_model=foot, toe_shift=0.2)


def _start(policy, pol_kw=None, **kw):
    """Stairs-v0 with ``kw``, the policy reset, and the names of the reference's phases."""
    env = gym.make("wbc_bench/Stairs-v0", **kw)
    pol = make_policy(policy, env, **(pol_kw or {}))
    obs, _ = env.reset(seed=0)
    pol.reset()
    return env, env.unwrapped, pol, obs, [ph.name for ph in env.unwrapped.sequence.phases]


def _climb(policy, pol_kw=None, probe=None, **kw):
    env, u, pol, obs, _ = _start(policy, pol_kw, **kw)
    term = trunc = False
    knee = []
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(pol(obs))
        knee.append(info["knee_torque_ratio"])
        if probe is not None:
            probe(u, pol, info)
    return term, info, np.asarray(knee)


def test_mcb_plus_climbs_one_5cm_step():
    """One 5 cm x 28 cm step, step-to gait, no toe-off: both feet end on the tread and the
    robot stands. The knee torque (ratio to its 176 Nm limit) has a 99th percentile of
    0.85 and touches the limit for 0.1 % of the ticks, while the hips rise onto the upper
    foot (seed 0). With ``hold_support_pose`` a supporting foot's compliance setpoint stays
    its contact pose."""
    switched, drift, plan_off, dtau, last = {}, [0.0], [0.0], [0.0], []

    def probe(u, pol, info):  # a placed foot's support setpoint: its pose at the switch (6.107)
        if last:
            dtau[0] = max(dtau[0], float(np.abs(info["tau"] - last[0]).max()))
        last[:] = [info["tau"].copy()]
        for i, n in enumerate(pol.ee):
            if n.endswith("_foot") and pol.ees.use_sup[i] and n not in pol.toe_off:
                x0 = switched.setdefault(n, pol.ee_target[n][0].copy())
                drift[0] = max(drift[0], float(np.abs(pol.ee_target[n][0] - x0).max()))
                plan = u.trajectory().ee.get(n)
                if plan is not None:
                    plan_off[0] = max(plan_off[0], float(np.abs(plan.pos - x0).max()))
            elif n in switched:
                del switched[n]

    term, info, knee = _climb("mcb_plus", {"hold_support_pose": True}, probe=probe, n_steps=1)
    assert not term and info["success"] and info["steps_climbed"] == 1
    assert info["max_step_height"] == pytest.approx(0.05)
    assert np.percentile(knee, 99) < 0.9 and (knee > 0.99).mean() < 0.01
    # the plan keeps a landed foot's press target (~1 cm inside the tread); with
    # hold_support_pose the support compliance keeps the contact pose (6.107; by default the
    # plan's target preloads it by ~10 N, which the 18 cm rail climbs need)
    assert plan_off[0] > 5e-3 and drift[0] == 0.0
    # torque steps: the stance foot's default load (lever rule, 6.108) steps to the full
    # weight at the start of a release (6.7.3 fades it): 11.4 Nm in one tick, measured;
    # fading it flips the marginal 18 cm rail climbs, so it steps
    assert dtau[0] < 15.0


@pytest.mark.slow
@pytest.mark.parametrize("policy", ["mcb", "mcb_plus"])
def test_climbs_three_5cm_steps(policy):
    """Issue [H] acceptance: three 5 cm steps without toe-off (thesis 9.1.2); the 99th
    percentile of the knee torque ratio stays below 0.9 (measured 0.82, seed 0)."""
    term, info, knee = _climb(policy, n_steps=3)
    assert not term and info["success"] and info["steps_climbed"] == 3
    assert info["max_step_height"] == pytest.approx(0.15)
    assert np.percentile(knee, 99) < 0.9


@pytest.mark.slow
def test_mcb_plus_climbs_three_10cm_steps():
    term, info, _ = _climb("mcb_plus", n_steps=3, step_height=0.10)
    assert not term and info["success"]


def test_mcb_plus_fails_a_15cm_step_without_toe_off():
    """The ladder's failing level: with the CoM kept at the height of the lower foot while
    the rear foot still stands (no toe-off), the front knee is bent ~1.37 rad when it takes
    the full weight and hits its 176 Nm limit; the robot falls in the swing (thesis: 18 cm
    steps need toe-off and the hand rail)."""
    term, info, knee = _climb("mcb_plus", n_steps=1, step_height=0.15)
    assert term and info["steps_climbed"] == 0
    assert knee.max() > 0.99


def test_feet_default_distribution():
    """``feet_default`` (6.108): every supporting foot gets f_z by the lever rule on the CoM
    target, the shares sum to m g less the rail's vertical default load while the hand
    grips, a single stance foot takes it all; without it no foot default is listed."""
    env = gym.make("wbc_bench/Stairs-v0", n_steps=1, step_height=0.18, toe_off=0.35, rail_support=True,
                   rail_offset=0.45, rail_height=0.95).unwrapped
    env.reset(seed=0)
    seq = env.sequence
    mg = seq.feet_weight
    assert mg == pytest.approx(env.model.body_subtreemass[env.model.body("pelvis").id] * 9.81)
    assert seq.hand_vertical["left_hand"] == pytest.approx(100.0)  # level palm: the load is vertical
    for ph in seq.phases:
        tr = seq.trajectory(ph.t0 + 0.5 * ph.duration)
        feet = [n for n in ("left_foot", "right_foot") if ph.support[n]]
        fz = {n: tr.F_def_support[n][2] for n in feet}
        hand = 100.0 if ph.support.get("left_hand") else 0.0
        assert sum(fz.values()) == pytest.approx(mg - hand), ph.name
        if len(feet) == 2:  # lever rule along the line between the soles
            pl, pr = ph.feet["left_foot"][0:2], ph.feet["right_foot"][0:2]
            d = pr - pl
            s = np.clip((tr.com.pos[0:2] - pl) @ d / (d @ d), 0, 1)
            assert fz["right_foot"] == pytest.approx(s * (mg - hand))
    off = gym.make("wbc_bench/Stairs-v0", n_steps=1, feet_default=False).unwrapped
    off.reset(seed=0)
    assert off.sequence.feet_weight is None
    assert "left_foot" not in off.trajectory(1.0).F_def_support


def test_placed_upper_foot_holds_without_internal_forces():
    """After the right foot is placed on an 18 cm tread with the CoM still over the lower
    foot, the feet's default distribution keeps the cQP from spreading the load evenly:
    the upper foot carries ~10 % (lever rule), its tangential force stays small (t/n
    measured <= 0.09 in the placement) and it does not slide (0.2 mm by 1.5 s into the
    next shift). (Without it: both CoPs on their heel edges, +-50 N in x and +-70 N in y
    between the feet, t/n 0.4-0.5, the upper foot slides 5.6 cm back by then; seed 0.)"""
    env, u, pol, obs, names = _start("mcb_plus", n_steps=1, step_height=0.18, toe_off=0.35)
    place = u.sequence.phases[names.index("place1_right_foot")]
    ri = u.contact_frame_names.index("right_foot")
    sole = u._sole["right_foot"]
    x0, ratio = None, []
    while u.data.time < place.t1 + 1.5:
        obs, _, term, _, info = env.step(pol(obs))
        assert not term
        if place.t0 + 0.5 * place.duration < u.data.time:
            x0 = u.data.site_xpos[sole].copy() if x0 is None else x0
            if u.data.time < place.t1:
                f = info["contact_wrench_local"][ri]
                ratio.append(np.hypot(f[0], f[1]) / max(f[2], 1.0))
    assert max(ratio) < 0.15
    assert np.linalg.norm(u.data.site_xpos[sole] - x0) < 0.002


def test_toe_off_plan():
    """With ``toe_off`` the rear foot's phases carry the inclination (ramped in ``toe``,
    held in ``release``, 0 in the swing) and the trajectory interface lists both feet."""
    env = gym.make("wbc_bench/Stairs-v0", n_steps=1, step_height=0.18, toe_off=0.35).unwrapped
    env.reset(seed=0)
    seq = env.sequence
    names = [ph.name for ph in seq.phases]
    assert "toe1_left_foot" in names and "toe1_right_foot" not in names  # only the rear foot
    toe = seq.phases[names.index("toe1_left_foot")]
    assert toe.toe == {"left_foot": (0.0, 0.35)}
    assert toe.com[2] - seq.phases[names.index("shift1_left_foot")].com[2] == pytest.approx(0.13 * np.sin(0.35))
    assert env.trajectory(toe.t0 + 0.5 * toe.duration).toe_off["left_foot"] == pytest.approx(0.175)
    swing = seq.phases[names.index("swing1_left_foot")]
    tr = env.trajectory(swing.t0 + 0.1)
    assert tr.toe_off == {"left_foot": 0.0, "right_foot": 0.0}
    with pytest.raises(ValueError, match="toe_off"):
        gym.make("wbc_bench/Stairs-v0", toe_off=1.0)


@pytest.mark.slow
def test_mcb_plus_climbs_18cm_with_toe_off():
    """E18 (thesis 9.1.2, Fig. 9.6): an 18 cm x 28 cm step needs the toe-off: MCB+ climbs it
    with the rear foot's toe-off, hips upright (without it, it falls from 12 cm on)."""
    term, info, _ = _climb("mcb_plus", n_steps=1, step_height=0.18, toe_off=0.35)
    assert not term and info["success"]


@pytest.mark.slow
def test_mcb_plus_climbs_18cm_without_toe_off_when_leaning():
    """With the trunk's forward lean (0.3 rad hip pitch while the front foot takes the
    weight) MCB+ climbs one 18 cm step even without toe-off (planned front knee 0.97 of its
    limit; executed: at the limit for 0.27 s); upright it falls from 12 cm on."""
    term, info, _ = _climb("mcb_plus", n_steps=1, step_height=0.18, lean=0.3)
    assert not term and info["success"]


@pytest.mark.slow
def test_toe_off_lowers_the_front_knee_torque():
    """Fig. 9.5: the toe-off lengthens the rear leg, the hip rises, the front knee bends less.
    On a 10 cm step (both variants climb it) the front knee's 99th-percentile torque ratio
    drops from the limit (1.0) to ~0.79 (thesis at 18 cm: 0.96 -> 0.76)."""
    from wbc_bench.experiments.thesis import _stairs_episode

    flat = _stairs_episode("mcb_plus", dict(n_steps=1, step_height=0.10), 0, False)
    toe = _stairs_episode("mcb_plus", dict(n_steps=1, step_height=0.10, toe_off=0.35), 0, False)
    assert not flat["fell"] and not toe["fell"]
    assert flat["p99"] > 0.95 and toe["p99"] < 0.85


@pytest.mark.slow
def test_mcb_plus_climbs_three_18cm_steps_with_toe_off_and_lean():
    """Issue [H] / E18: three 18 x 28 cm steps (a normal staircase) with the rear foot's
    toe-off, the trunk's forward lean (0.3 rad), MCB+ tracking the swing foot (6.3) and a
    2 cm CoP margin (``E18_STAIR_KWARGS``): all three climbed, the front knee's
    99th-percentile torque ratio below 0.9 (measured 0.83, never at the limit; seed 0).
    Without the tracking it falls in step 2, without the margin in step 1."""
    from wbc_bench.experiments.thesis import E18_STAIR_KWARGS, _stairs_episode

    r = _stairs_episode("mcb_plus", dict(n_steps=3, step_height=0.18, toe_off=0.35, lean=0.3), 0, False,
                        policy_kwargs=E18_STAIR_KWARGS)
    assert not r["fell"] and r["climbed"] == 3
    assert r["p99"] < 0.9 and r["at_limit_s"] < 0.05


@pytest.mark.slow
@pytest.mark.xfail(reason="three 18 cm steps with toe-off, hips upright and the full sole: falls in step 1 (the "
                          "placed front foot's CoP sits at its heel edge while the CoM shifts onto it and the foot "
                          "rolls back ~6 cm); the staircase needs the lean and the CoP margin (test above)",
                   strict=True)
def test_mcb_plus_climbs_three_18cm_steps_with_toe_off():
    term, info, _ = _climb("mcb_plus", n_steps=3, step_height=0.18, toe_off=0.35)
    assert not term and info["success"]


def test_rail_plan_reaches_and_regrips():
    """With ``rail_support`` the left hand reaches the rail after ``stand`` (hmove0, hgrasp0),
    grips with the edge model and the plan's default load, and re-grips before a cycle
    whose grip lies ahead; its grips are reachable (whole-body IK)."""
    env = gym.make("wbc_bench/Stairs-v0", n_steps=1, rail_support=True, rail_offset=0.45, rail_height=1.0)
    _, info = env.reset(seed=0)
    u = env.unwrapped
    seq = u.sequence
    names = [ph.name for ph in seq.phases]
    assert names[1:3] == ["hmove0", "hgrasp0"] and "hgrasp1_left_foot" in names
    assert seq.edge_support == ("left_hand",)
    grip = seq.phases[names.index("hgrasp0")].hands["left_hand"]
    assert grip[1] == pytest.approx(0.45)  # on the rail's centre line
    tr = u.trajectory(seq.phases[names.index("shift1_right_foot")].t0)
    assert tr.support["left_hand"] and tr.edge_support == ("left_hand",)
    np.testing.assert_allclose(tr.F_def_support["left_hand"], [0, 0, 100.0, 0, 0, 0])
    assert "left_hand" in u.cfg.allowed_contacts
    kf = {k.phase: k for k in u.plan_keyframes()}
    for name in ("hgrasp0", "hgrasp1_left_foot"):  # the grips are reachable, palm on the rail
        assert kf[name].ik.converged and kf[name].static.balanced and "left_hand" in kf[name].support
    # the plan check is honest about the rest: the left foot's swing keyframes do not reach
    # the grip (IK error ~0.2 m), though MCB+ climbs (test_mcb_plus_climbs_5cm_with_the_rail)
    assert info["plan_first_infeasible"] == "swing1_left_foot"


@pytest.mark.parametrize("grasp", [True, False])
def test_mcb_plus_grips_the_rail(grasp):
    """MCB+ follows the rail plan: the hand moves over the rail (palm down, fingers forward
    and out), the fader loads it, and during the first weight shift the rail carries the
    plan's share. With the fingers closed (``rail_grasp``, default) the palm stays where
    they closed (< 2 mm; 1.4 cm from the planned grip, the press target inside the bar)
    and the rail carries >= 50 N on average (measured 55 N: the elbow's 40 Nm limit,
    6.14, caps the plan's 100 N), always pushing (world f_z >= 20 N: the closed hand does
    not hold the robot up); with the palm resting on the 4 cm bar it slides up to 5 cm
    (seed 0)."""
    env, u, pol, obs, names = _start("mcb_plus", n_steps=1, rail_support=True, rail_offset=0.45, rail_height=1.0,
                                     rail_grasp=grasp)
    shift = u.sequence.phases[names.index("shift1_right_foot")]
    grip = u.sequence.phases[names.index("hgrasp0")].hands["left_hand"]
    hi = u.contact_frame_names.index("left_hand")
    palm = u.model.site(u.robot_spec.contact("left_hand").site).id
    fz, err, closed, pos = [], [], [], []
    term = False
    while u.data.time < shift.t1 and not term:
        obs, _, term, _, info = env.step(pol(obs))
        if u.data.time > shift.t0:
            fz.append(info["contact_wrench"][hi][2])
            err.append(np.linalg.norm(u.data.site_xpos[palm] - grip))
            pos.append(u.data.site_xpos[palm].copy())
            closed.append(info["rail_grasp"])
    assert not term
    assert all(closed) if grasp else not any(closed)
    assert np.mean(fz) >= 50.0 and min(fz) >= 20.0
    assert max(err) < (0.02 if grasp else 0.05)  # closed: where the fingers closed, 1.4 cm from the plan
    if grasp:
        assert np.ptp(np.asarray(pos), axis=0).max() < 0.002


def test_rail_grasp_opens_and_closes():
    """The closed fingers (a connect constraint) hold only while a grip phase runs and the
    palm is over the bar: open at reset and while the hand moves (hmove), closed after
    hgrasp starts; a palm beside the bar or too high above it does not close them."""
    from wbc_bench.envs.stairs import GRASP_HEIGHT, GRASP_RADIUS

    env = gym.make("wbc_bench/Stairs-v0", n_steps=1, rail_support=True, rail_offset=0.45, rail_height=1.0).unwrapped
    env.reset(seed=0)
    e = env.model.equality("rail_grasp").id
    assert not env.data.eq_active[e]
    env._update_grasp("hgrasp0")  # the hand hangs beside the body, far from the rail
    assert not env.data.eq_active[e]
    hand = env.robot_spec.contact("left_hand")
    p = env.data.site_xpos[env.model.site(hand.site).id]
    o, d = env._rail["origin"], env._rail["direction"]
    assert np.linalg.norm((p - o) - ((p - o) @ d) * d) > GRASP_RADIUS
    side = np.cross([0.0, 0.0, 1.0], d)
    side /= np.linalg.norm(side)
    up = np.cross(d, side)
    for off in (1.2 * GRASP_RADIUS * side, -1.2 * GRASP_RADIUS * side, -(GRASP_HEIGHT + 0.01) * up):
        env._rail = dict(env._rail, origin=p - 0.3 * d + off)  # palm beside / above the bar
        env._update_grasp("hgrasp0")
        assert not env.data.eq_active[e]
    env._rail = dict(env._rail, origin=p - 0.3 * d - 0.04 * up)  # palm 4 cm above the bar: closes
    env._update_grasp("hgrasp0")
    assert env.data.eq_active[e]
    b = env.model.body(hand.body).id
    anchor = env.data.xpos[b] + env.data.xmat[b].reshape(3, 3) @ env.model.eq_data[e, 0:3]
    np.testing.assert_allclose(anchor, p, atol=1e-9)  # the palm point, held where it is
    np.testing.assert_allclose(env.model.eq_data[e, 3:6], p, atol=1e-12)
    env._update_grasp("hmove1_left_foot")
    assert not env.data.eq_active[e]
    no = gym.make("wbc_bench/Stairs-v0", n_steps=1, rail_support=True, rail_grasp=False).unwrapped
    assert no.model.neq == 0


@pytest.mark.slow
def test_mcb_plus_climbs_5cm_with_the_rail():
    """One 5 cm step with the left hand on the rail (grip, re-grip; closed fingers: mean
    rail load 100 N between the first shift and the re-grip, measured)."""
    term, info, _ = _climb("mcb_plus", n_steps=1, rail_support=True, rail_offset=0.45, rail_height=1.0)
    assert not term and info["success"]


@pytest.mark.slow
def test_mcb_plus_climbs_18cm_with_toe_off_and_the_rail():
    """Issue [H] acceptance / E18: an 18 cm x 28 cm step with the rear foot's toe-off and
    the left hand on the rail (grip, re-grip before the left foot's cycle), MCB+'s
    defaults, hips upright: climbed (seed 0: front knee at its limit for 35 ms, p99 0.985;
    the closed hand carries 37 N on average through the left foot's cycle)."""
    env, u, pol, obs, _ = _start("mcb_plus", n_steps=1, step_height=0.18, toe_off=0.35, rail_support=True,
                                 rail_offset=0.45, rail_height=0.95)
    hi = u.contact_frame_names.index("left_hand")
    term = trunc = False
    front, fz, closed = [], [], []
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(pol(obs))
        front.append(info["front_knee_torque_ratio"])
        if info["phase"].endswith("1_left_foot") and not info["phase"].startswith("h"):
            fz.append(info["contact_wrench"][hi][2])
        closed.append(info["rail_grasp"])
    assert not term and info["success"]
    assert (np.asarray(front) > 0.99).sum() * u.dt < 0.2
    assert np.mean(fz) >= 20.0 and np.mean(closed) > 0.5


@pytest.mark.slow
def test_mcb_plus_climbs_three_18cm_steps_with_toe_off_and_the_rail():
    """Three 18 cm x 28 cm steps (a normal staircase) with toe-off and the left hand on the
    rail, MCB+'s defaults, hips upright: climbed (seed 0: front knee at its limit for
    0.22 s, p99 0.986; 96 s). Without the rail the same staircase is a strict xfail
    (test_mcb_plus_climbs_three_18cm_steps_with_toe_off): the thesis' 18 cm climb needs
    the toe-off *and* the rail (9.1.2). The fingers close in 4 of the 6 grips; from the
    second step's left-foot re-grip on, the palm lands 2-7 cm outwards of the bar's centre
    line and rests on its edge (measured, not asserted)."""
    term, info, _ = _climb("mcb_plus", n_steps=3, step_height=0.18, toe_off=0.35, rail_support=True,
                           rail_offset=0.45, rail_height=0.95)
    assert not term and info["success"] and info["steps_climbed"] == 3
