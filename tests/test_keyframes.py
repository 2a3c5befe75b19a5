"""Whole-body keyframes (wbc_bench.plans.keyframes): IK with pink, static balance and torques."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pinocchio as pin
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.wbc.contacts import toe_off_sole_pose
from wbc_bench.plans.keyframes import WholeBodyIK, static_check
from wbc_bench.wbc.model import RobotModel

FEET = ("left_foot", "right_foot")


@pytest.fixture(scope="module")
def stand():
    env = gym.make("wbc_bench/Stand-v0").unwrapped
    env.reset(seed=0)
    rm = RobotModel(spec=env.robot_spec)
    rm.bind_mujoco(env.model)
    q = rm.q_from_mujoco(env.data.qpos)
    st = rm.update(q, np.zeros(rm.nv))
    feet = {n: (st.frame_pos[n].copy(), st.frame_rot[n].copy()) for n in FEET}
    yield rm, q, feet
    env.close()


def _rnea_joint_torques(rm: RobotModel, q: np.ndarray, wrenches: dict, toe: dict) -> np.ndarray:
    """g(q) - sum J_i^T F_i in Pinocchio's coordinates (static equilibrium)."""
    pm = rm.pin_model
    pd = pm.createData()
    g = pin.rnea(pm, pd, q, np.zeros(pm.nv), np.zeros(pm.nv))
    pin.computeJointJacobians(pm, pd, q)
    pin.updateFramePlacements(pm, pd)
    out = g.copy()
    for n, F in wrenches.items():
        fid = rm._frame_ids[n]
        J = pin.getFrameJacobian(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED).copy()
        if n in toe:  # the toe edge: shifted point r = R d
            r = pd.oMf[fid].rotation @ np.array([rm.spec.contact(n).px[1], 0.0, 0.0])
            J[0:3] -= np.cross(r, J[3:6].T).T
        out -= J.T @ F
    return out


@pytest.mark.parametrize("toe", [{}, {"right_foot": 0.3}])
def test_static_torques_equal_rnea(stand, toe):
    """tau = -J'^T F in CoM coordinates (6.17) equals the generalized gravity minus the
    contact wrenches' generalized forces; the floating-base rows balance; sum f_z = m g."""
    rm, q, _ = stand
    chk = static_check(rm, q, FEET, toe_off=toe)
    assert chk.balanced and chk.residual < 1e-2  # N: the weighted residuum of (6.108)
    full = _rnea_joint_torques(rm, q, chk.wrenches, toe)
    assert np.abs(full[:6]).max() < 1e-2  # N, Nm
    np.testing.assert_allclose(full[6:][rm.actuated_idx], chk.tau, atol=1e-3)
    assert sum(F[2] for F in chk.wrenches.values()) == pytest.approx(rm.mass * 9.81, rel=1e-6)
    assert chk.within_limits and chk.max_tau_ratio < 0.5


def test_com_outside_the_support_is_not_balanced(stand):
    """Standing on the left foot alone with the CoM between the feet (9 cm to its side):
    no contact wrench within the sole's CoP rectangle carries m g."""
    rm, q, _ = stand
    chk = static_check(rm, q, ("left_foot",))
    assert not chk.balanced and not chk.within_limits
    assert chk.residual > 10.0  # N / Nm: the missing moment about the sole


def test_ik_reaches_a_lowered_com_with_fixed_feet(stand):
    rm, q, feet = stand
    ik = WholeBodyIK(rm)
    pin.centerOfMass(rm.pin_model, rm.data, q)
    com0 = rm.data.com[0].copy()
    target = com0 + np.array([0.03, 0.0, -0.05])
    res = ik.solve(q, feet, target)
    assert res.converged, (res.contact_error, res.com_error)
    assert res.com_error < 1e-4 and res.contact_error < 1e-4
    np.testing.assert_allclose(res.com, target, atol=2e-4)
    assert res.limit_margin >= 0.0
    st = rm.update(res.q, np.zeros(rm.nv))
    for n, (p, R) in feet.items():
        np.testing.assert_allclose(st.frame_pos[n], p, atol=2e-4)


def test_ik_reports_an_unreachable_com(stand):
    """A CoM 30 cm above its standing height is beyond the legs' reach."""
    rm, q, feet = stand
    pin.centerOfMass(rm.pin_model, rm.data, q)
    res = WholeBodyIK(rm, max_iter=100).solve(q, feet, rm.data.com[0] + np.array([0.0, 0.0, 0.3]))
    assert not res.converged
    assert res.com_error > 0.1


def test_knee_torque_grows_with_the_squat_depth(stand):
    """The knee's lever arm grows as the knees bend (Fig. 9.5): the static knee torque of
    a 15 cm squat is > 1.3x that of a 5 cm squat (measured 0.47 vs 0.32 of the limit,
    hips upright)."""
    rm, q, feet = stand
    pin.centerOfMass(rm.pin_model, rm.data, q)
    com0 = rm.data.com[0].copy()
    ik = WholeBodyIK(rm)
    ratios = []
    for dz in (0.05, 0.15):
        res = ik.solve(q, feet, com0 - np.array([0.0, 0.0, dz]))
        assert res.converged
        ratios.append(static_check(rm, res.q, FEET).ratio("left_knee"))
    assert ratios[1] > 1.3 * ratios[0]


def test_toe_off_sole_pose_rolls_about_the_edge():
    R = np.eye(3)
    edge = np.array([0.13, 0.0, 0.0])
    p, Rs = toe_off_sole_pose(edge, R, 0.3, 0.13)
    np.testing.assert_allclose(p + Rs @ np.array([0.13, 0.0, 0.0]), edge, atol=1e-12)  # edge stays
    assert p[2] == pytest.approx(0.13 * np.sin(0.3))  # heel up: the sole site rises
    assert (Rs @ np.array([1.0, 0.0, 0.0]))[2] < 0  # the sole's x axis points down (toe down)


@pytest.mark.parametrize("height, toe, feasible, lo, hi", [
    (0.05, 0.0, True, 0.5, 0.9),
    (0.18, 0.0, False, 1.1, 1.3),
    (0.18, 0.35, None, 0.95, 1.05),
])
def test_stairs_plan_check(height, toe, feasible, lo, hi):
    """The reference plan's keyframes (hips upright, as MCB holds them): 18 cm steps
    without toe-off need 1.18x the front knee's maximum torque (thesis Fig. 9.5: 96 %);
    with toe-off they sit at the limit (thesis 76 %), so their feasibility is not
    asserted: 1.004x (feasible) with OpenBLAS' Haswell kernels, 1.008x (infeasible) with
    its Zen kernels (the whole-body IK stops at 1 mm, and the rounding changes where),
    1.015x with the IK converged to 1e-5; 5 cm steps need 0.84x (seed 0)."""
    env = gym.make("wbc_bench/Stairs-v0", step_height=height, toe_off=toe, n_steps=1)
    _, info = env.reset(seed=0)
    if feasible is not None:
        assert info["plan_feasible"] is feasible
    assert lo < info["plan_front_knee_ratio"] < hi
    if feasible is False:
        assert info["plan_first_infeasible"].startswith("release1")
    kfs = env.unwrapped.plan_keyframes()
    assert all(k.ik.converged and k.static.balanced for k in kfs)
    env.close()


def test_toe_off_lowers_the_static_front_knee_torque():
    r = {}
    for toe in (0.0, 0.35):
        env = gym.make("wbc_bench/Stairs-v0", step_height=0.18, toe_off=toe, n_steps=1)
        r[toe] = env.reset(seed=0)[1]["plan_front_knee_ratio"]
        env.close()
    assert r[0.35] < 0.9 * r[0.0]  # measured x 0.85; thesis: 96 % -> 76 % (x 0.79)


def test_ik_postures_give_the_keyframes_as_q_d():
    """``ik_postures``: the trajectory's q_d (Table 6.2) is the keyframe posture at the end
    of each phase and blends from the previous one; MCB takes it as its null-space posture.
    (Measured: it does not help the climbs, MCB+ falls on one 18 cm step with toe-off with
    it and climbs without it; default off.)"""
    from wbc_bench.controllers import make_policy

    env = gym.make("wbc_bench/Stairs-v0", n_steps=1, ik_postures=True)
    env.reset(seed=0)
    u = env.unwrapped
    kf = {k.phase: k for k in u.plan_keyframes()}
    ph = u.sequence.phases[2]
    names = u.sequence.posture_joints
    q_end = np.array(list(u.trajectory(ph.t1 - 1e-6).q_d.values()))
    np.testing.assert_allclose(q_end, kf[ph.name].ik.q[7:], atol=1e-6)
    q_mid = np.array(list(u.trajectory(ph.t0 + 0.5 * ph.duration).q_d.values()))
    prev = kf[u.sequence.phases[1].name].ik.q[7:]
    np.testing.assert_allclose(q_mid, 0.5 * (prev + kf[ph.name].ik.q[7:]), atol=1e-6)  # min-jerk at s = 1/2
    pol = make_policy("mcb", env)
    pol.reset()
    obs, _ = env.reset(seed=0)
    pol(obs)
    i = names.index("left_knee")
    assert pol.q_d[pol.model.joint_index("left_knee")] == pytest.approx(kf["stand"].ik.q[7 + i], abs=1e-6)
    with pytest.raises(ValueError, match="check_plan"):
        gym.make("wbc_bench/Stairs-v0", ik_postures=True, check_plan=False)


def test_forward_lean_lowers_the_planned_front_knee_torque():
    """The trunk's forward lean of stair ascent (``lean``, hip pitch while the upper foot
    takes the weight) moves load from the front knee to the hip: on 18 x 28 cm the planned
    front-knee ratio drops from 1.18 / 1.00 (no toe-off / toe-off, hips upright) to 0.97 /
    0.81 with 0.3 rad (thesis, Fig. 9.5: 0.96 / 0.76)."""
    r = {}
    for toe in (0.0, 0.35):
        env = gym.make("wbc_bench/Stairs-v0", step_height=0.18, toe_off=toe, n_steps=1, lean=0.3)
        _, info = env.reset(seed=0)
        r[toe] = info["plan_front_knee_ratio"]
        assert info["plan_feasible"]
        seq = env.unwrapped.sequence
        rel = next(ph for ph in seq.phases if ph.name == "release1_left_foot")
        R = env.unwrapped.trajectory(rel.t0 + 0.5 * rel.duration).com.rot @ seq.hip_rot0.T
        assert np.arccos(R[0, 0]) == pytest.approx(0.3, abs=1e-6) and R[0, 2] > 0  # pitched forward
        env.close()
    assert 0.9 < r[0.0] < 1.0 and 0.75 < r[0.35] < 0.85
    with pytest.raises(ValueError, match="lean"):
        gym.make("wbc_bench/Stairs-v0", lean=0.7)
