"""The TORO-like robot matches the thesis' facts (ch. 5, 3.4.2)."""

import mujoco
import numpy as np
import pytest

from wbc_bench.robots.toro_like import JOINTS, RobotParams, build_robot_spec, stand_qpos, toro_like_spec


@pytest.fixture(scope="module")
def mj():
    m = build_robot_spec(with_floor=True).compile()
    return m, mujoco.MjData(m)


def test_mass_and_height(mj):
    m, d = mj
    assert abs(m.body_mass.sum() - 76.4) <= 0.5
    mujoco.mj_forward(m, d)  # qpos0: straight legs
    top = d.geom_xpos[m.geom("head_geom").id][2] + m.geom_size[m.geom("head_geom").id][0]
    sole = d.site_xpos[m.site("left_sole_site").id][2]
    assert abs((top - sole) - 1.74) <= 0.02


def test_joint_counts_and_limits(mj):
    m, _ = mj
    assert len(JOINTS) == 25
    assert m.nu == 27  # 25 motors + 2 neck servos
    assert m.njnt == 1 + 27
    names = [j.name for j in JOINTS]
    assert sum(n.startswith(("left_hip", "left_knee", "left_ankle")) for n in names) == 6
    assert sum(n.startswith(("left_shoulder", "left_elbow", "left_wrist")) for n in names) == 6
    elbow = {j.name: j.tau_max for j in JOINTS}
    assert elbow["left_elbow"] == elbow["right_elbow"] == 40.0
    for j in JOINTS:  # actuator range equals the documented torque limit
        a = m.actuator(j.name).id
        np.testing.assert_allclose(m.actuator_ctrlrange[a], [-j.tau_max, j.tau_max])


def test_sole_geometry_gives_thesis_cop_range(mj):
    """Sole 0.21 x 0.095 m; the sole site sees p_x in [-0.08, 0.13], |p_y| <= 0.0475 >= 0.045."""
    m, d = mj
    mujoco.mj_forward(m, d)
    g = m.geom("left_foot_geom").id
    s = m.site("left_sole_site").id
    half = m.geom_size[g]
    np.testing.assert_allclose(2 * half[:2], [0.21, 0.095])
    R = d.site_xmat[s].reshape(3, 3)
    c = R.T @ (d.geom_xpos[g] - d.site_xpos[s])  # box centre in the sole frame
    np.testing.assert_allclose([c[0] - half[0], c[0] + half[0]], [-0.08, 0.13], atol=1e-12)
    assert c[2] - half[2] == pytest.approx(0.0, abs=1e-12)  # site at the sole surface
    spec = toro_like_spec()
    f = spec.contact("left_foot")
    assert f.px == (-0.08, 0.13) and f.py == (-0.045, 0.045) and f.f_min == 50.0
    k = spec.contact("left_knee")
    assert (k.px[1] - k.px[0], k.py[1] - k.py[0]) == pytest.approx((0.18, 0.03))
    assert spec.contact("right_hand").kind == "point" and spec.contact("right_hand").f_min == 20.0


def test_stand_key_puts_soles_on_the_floor(mj):
    m, d = mj
    d.qpos[:] = stand_qpos(m)
    mujoco.mj_forward(m, d)
    for side in ("left", "right"):
        p = d.site_xpos[m.site(f"{side}_sole_site").id]
        assert abs(p[2]) < 1e-9
        assert abs(abs(p[1]) - 0.1) < 1e-9  # feet 0.2 m apart
        # sole frame aligned with the world (flat foot)
        np.testing.assert_allclose(d.site_xmat[m.site(f"{side}_sole_site").id].reshape(3, 3), np.eye(3), atol=1e-9)


def test_mass_scale_parameter():
    m = build_robot_spec(RobotParams(mass_scale=1.05)).compile()
    assert m.body_mass.sum() == pytest.approx(1.05 * 76.4, rel=1e-9)
    with pytest.raises(ValueError, match="mass_scale"):
        RobotParams(mass_scale=3.0)
