"""The robot zoo (wbc_bench.robots.zoo): published humanoids from example-robot-data,
built from their URDF. MuJoCo and the controllers' Pinocchio model agree (mass matrix,
bias forces, CoM and its Jacobian, contact-frame Jacobians), and both keep the file's
masses and CoM (Pinocchio's own URDF parser as the reference)."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from helpers import assert_model_matches_mujoco, random_state
from wbc_bench.robots import zoo

pytest.importorskip("cmeel")
try:
    zoo.robot_data_dir()
except zoo.RobotDataMissing as e:
    pytest.skip(str(e), allow_module_level=True)

ROBOTS = zoo.list_zoo_robots()



@pytest.fixture(scope="module", params=ROBOTS)
def pair(request):
    from wbc_bench.wbc.model import RobotModel

    spec = zoo.zoo_robot_spec(request.param)
    mj = mujoco.MjModel.from_xml_string(spec.mjcf)
    model = RobotModel(spec)
    model.bind_mujoco(mj)
    return request.param, mj, mujoco.MjData(mj), model


def _random_state(name, mj, rng):
    return random_state(mj, zoo.zoo_stand_qpos(name, mj), rng)


@pytest.mark.parametrize("seed", range(3))
def test_dynamics_match_mujoco(pair, seed):
    """M, bias forces, CoM, CoM Jacobian and contact-frame Jacobians agree to 1e-8."""
    name, mj, d, model = pair
    qpos, qvel = _random_state(name, mj, np.random.default_rng(seed))
    assert_model_matches_mujoco(mj, d, model, qpos, qvel)


def test_the_model_keeps_the_files_masses_and_com(pair):
    """Pinocchio's URDF parser on the original file (free-flyer root) gives the same total
    mass and, in the nominal posture, the same CoM: the URDF import, the added sole boxes
    and sites change no inertia. (The model's MJCF text, which MuJoCo and Pinocchio both
    read, keeps 6 significant digits of the file's numbers: 1e-6 relative.)"""
    name, mj, d, model = pair
    robot = zoo.ZOO[name]
    urdf = str(zoo.robot_data_dir() / robot.package / robot.urdf)
    ref = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    assert sum(i.mass for i in ref.inertias) == pytest.approx(model.mass, rel=1e-6)
    assert model.mass == pytest.approx(float(mj.body_mass.sum()), rel=1e-12)
    qpos = zoo.zoo_stand_qpos(name, mj)
    q_ref = pin.neutral(ref)
    q_ref[0:3] = qpos[0:3]
    q_ref[3:7] = [qpos[4], qpos[5], qpos[6], qpos[3]]
    for jn in model.spec.joint_names + model.spec.passive_joint_names:
        jid = ref.getJointId(jn)
        q_ref[ref.joints[jid].idx_q] = qpos[mj.jnt_qposadr[mj.joint(jn).id]]
    d.qpos[:] = qpos
    mujoco.mj_forward(mj, d)
    com_ref = pin.centerOfMass(ref, ref.createData(), q_ref)
    np.testing.assert_allclose(d.subtree_com[mj.body(model.spec.base_body).id], com_ref, atol=1e-6)


def test_spec_numbers_come_from_the_files(pair):
    """Effort limits are the URDF's, soles the foot geometry's footprint, the nominal
    posture the SRDF's reference state where the file has one."""
    name, mj, d, model = pair
    spec = model.spec
    for jn, tau in zip(spec.joint_names, spec.tau_max):
        a = mj.actuator(jn)
        assert a.forcerange[1] == tau and a.ctrlrange[1] == tau and tau > 0
    foot = spec.contact("left_foot")
    assert foot.px[0] < 0 < foot.px[1] and foot.py[0] < 0 < foot.py[1]
    assert 0.12 < foot.px[1] - foot.px[0] < 0.3 and 0.04 < foot.py[1] - foot.py[0] < 0.2
    if zoo.ZOO[name].srdf is not None:
        assert spec.nominal_posture  # from the SRDF
    qpos = zoo.zoo_stand_qpos(name, mj)
    d.qpos[:] = qpos
    mujoco.mj_forward(mj, d)
    soles = [d.site_xpos[mj.site(f"{s}_sole_site").id] for s in ("left", "right")]
    assert min(p[2] for p in soles) == pytest.approx(0.0, abs=1e-12)
    assert abs(soles[0][2] - soles[1][2]) < 1e-3  # a symmetric posture: both soles on the ground


def test_unknown_robot_and_missing_package_are_named(monkeypatch):
    with pytest.raises(ValueError, match="zoo robots: 'alexander', 'g1', 'talos'"):
        zoo.zoo_robot_spec("asimo")
    from importlib import metadata

    def missing(name):
        raise metadata.PackageNotFoundError(name)

    monkeypatch.setattr(zoo.metadata, "distribution", missing)
    with pytest.raises(zoo.RobotDataMissing, match=r'pip install "wbc-bench\[robots\]"'):
        zoo.robot_data_dir()


def test_the_robots_page_is_the_render_of_the_models():
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    r = subprocess.run([sys.executable, "scripts/robots_page.py", "--check"], cwd=root, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


# --------------------------------------------------------------------------- the zoo in the envs
def _run(env, pol, seed=0):
    obs, _ = env.reset(seed=seed)
    pol.reset()
    com = []
    while True:
        obs, _, term, trunc, info = env.step(pol(obs))
        com.append(info["com_pos"])
        if term or trunc:
            return info, np.array(com), term


@pytest.mark.parametrize("robot", ROBOTS)
def test_mcb_stands_5s_with_estimated_state(robot):
    """MCB (its state observer, no privileged state) holds the robot 5 s; its CoM stays
    within 2 cm of where it started horizontally (the soles' CoP range is >= 5 cm)."""
    import gymnasium as gym

    from wbc_bench.controllers import make_policy

    env = gym.make("wbc_bench/Stand-v0", robot=robot, episode_seconds=5.0)
    info, com, term = _run(env, make_policy("mcb", env))
    assert not term and info["time"] == pytest.approx(5.0)
    assert np.max(np.linalg.norm(com[:, :2] - com[0, :2], axis=1)) < 0.02


@pytest.mark.parametrize("robot", ROBOTS)
def test_mcb_survives_a_push_proportional_to_its_mass(robot):
    """A 0.1 s push of 0.3 m/s x the robot's mass on the pelvis (TORO-like MCB: 28 N s =
    0.37 m/s survived): MCB recovers, pd_hold's limit is not above MCB's."""
    import gymnasium as gym

    from wbc_bench.controllers import make_policy
    from wbc_bench.robots import get_robot

    impulse = round(0.3 * get_robot(robot).mass, 1)
    env = gym.make("wbc_bench/Push-v0", robot=robot, impulse=impulse, episode_seconds=4.0)
    info, com, term = _run(env, make_policy("mcb", env))
    assert not term, f"{robot}: fell at {info['time']:.2f} s after a {impulse} N s push"
    assert np.ptp(com[:, 0]) > 0.01  # the push moved the CoM


@pytest.mark.parametrize("policy", ["mcb_plus", "mcb_pc", "mcb_act"])
@pytest.mark.parametrize("robot", ROBOTS)
def test_mcb_variants_hold_the_robot_through_a_push(robot, policy):
    """MCB+, MCB-PC and MCB-ACT (the feet are the end-effectors they need) with the same
    scaled gains: a 0.2 m/s x mass push at t = 1 s, standing at t = 3 s with the CoM back
    within 5 cm of where it started."""
    import gymnasium as gym

    from wbc_bench.controllers import make_policy
    from wbc_bench.robots import get_robot

    impulse = round(0.2 * get_robot(robot).mass, 1)
    env = gym.make("wbc_bench/Push-v0", robot=robot, impulse=impulse, episode_seconds=3.0)
    pol = make_policy(policy, env)
    info, com, term = _run(env, pol)
    assert not term, f"{robot}, {policy}: fell at {info['time']:.2f} s after a {impulse} N s push"
    assert np.linalg.norm(com[-1, :2] - com[0, :2]) < 0.05
    assert pol.diagnostics["n_fallbacks"] == 0


@pytest.mark.parametrize("robot", ROBOTS)
def test_a_zero_pd_action_holds_the_nominal_posture(robot):
    """pd mode's gains follow the robot's own loads (default_pd_gains(robot)): a zero
    action stands 5 s."""
    import gymnasium as gym

    from wbc_bench.envs.base import default_pd_gains

    env = gym.make("wbc_bench/Stand-v0", robot=robot, control="pd", episode_seconds=5.0)
    u = env.unwrapped
    assert u.cfg.pd_kp == default_pd_gains(robot)[0]
    assert env.action_space.shape == (len(u.robot.joints),)
    env.reset(seed=0)
    for _ in range(u.max_steps):
        _, _, term, trunc, info = env.step(np.zeros(u.n_act, np.float32))
        assert not term
    assert trunc


def test_categories_built_for_the_toro_like_body_refuse_other_robots():
    import gymnasium as gym

    with pytest.raises(ValueError, match="robot='g1' is not supported: this scene is built for 'toro_like'"):
        gym.make("wbc_bench/Stairs-v0", robot="g1")
    with pytest.raises(ValueError, match="robot='asimo'; valid: 'toro_like', 'alexander', 'g1', 'talos'"):
        gym.make("wbc_bench/Stand-v0", robot="asimo")


@pytest.mark.slow
@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("env_id", ["wbc_bench/PlatformTilt-v0", "wbc_bench/CompliantMat-v0"])
def test_mcb_holds_the_robot_on_the_default_level(robot, env_id):
    """PlatformTilt's 4 deg sine and CompliantMat's 70 kPa foam, 10 s (pd_hold falls on both)."""
    import gymnasium as gym

    from wbc_bench.controllers import make_policy

    env = gym.make(env_id, robot=robot)
    info, _, term = _run(env, make_policy("mcb", env))
    assert not term, f"{robot} on {env_id}: fell at {info['time']:.2f} s"


def test_evaluate_checks_the_robot_against_the_protocols_categories():
    from wbc_bench.scoring.commands import check_env_overrides, check_protocol_robot
    from wbc_bench.scoring.protocol import load_protocol

    check_env_overrides({"robot": "g1"})
    check_protocol_robot(load_protocol("quick"), {"robot": "g1"})  # stand, push, tilt, translation
    with pytest.raises(ValueError, match=r"protocol 'standard' has categories .*stairs \(wbc_bench/Stairs-v0\)"):
        check_protocol_robot(load_protocol("standard"), {"robot": "g1"})
    with pytest.raises(ValueError, match="--env robot='asimo'; valid: toro_like"):
        check_env_overrides({"robot": "asimo"})
