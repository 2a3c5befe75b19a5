"""Scenes of the thesis experiments reproduced with MCB (issue [B]); not registered ids.

``BoxLiftScene`` (E2, thesis 6.1.3, Fig. 6.4): a box of 12.2 kg on a table in front of the
robot, held at its sides by both palms; the grasp is a pair of weld constraints
(hand body <-> box) switched on at reset with the relative pose of the ``stand`` keyframe.

``HandWallScene`` (E1, thesis 6.1.3, Fig. 6.3): the right hand rests sideways against a
vertical support at shoulder height (TORO: 1.42 m above the floor); feet and right hand
(point contact, f_min = 20 N) support the robot, the left hand is an interaction task.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from wbc_bench.envs.base import EnvConfig, MultiContactBalanceEnv, check_range
from wbc_bench.envs.scene import add_static_box
from wbc_bench.robots.toro_like import build_robot_spec, stand_qpos, STAND_POSTURE

__all__ = ["HandWallScene", "HandWallConfig", "E1_RIGHT_ARM", "BoxLiftScene", "BoxLiftConfig", "E2_ARMS", "E11_ARMS", "arm_ik",
           "robot_geom_within"]

#: Right arm abducted with the palm facing the wall on the right (palm site at about
#: (0.10, -0.64, 1.38) m; found by inverse kinematics of the palm site, z axis = +y). The
#: elbow is bent (1.35 rad) so that the hand can stay on the wall while the CoM moves
#: 17 cm towards it and 10 cm away from it.
E1_RIGHT_ARM: dict[str, float] = {
    "right_shoulder_pitch": -0.227, "right_shoulder_roll": -0.619, "right_shoulder_yaw": -1.3752,
    "right_elbow": 1.3483, "right_wrist_yaw": 0.3852, "right_wrist_pitch": -1.1363,
}


def _site_pose(posture: dict[str, float], site: str) -> tuple[np.ndarray, np.ndarray]:
    m = build_robot_spec().compile()
    d = mujoco.MjData(m)
    d.qpos[:] = stand_qpos(m, posture={**STAND_POSTURE, **posture})
    mujoco.mj_kinematics(m, d)
    s = m.site(site).id
    return d.site_xpos[s].copy(), d.site_xmat[s].reshape(3, 3).copy()


def robot_geom_within(m: mujoco.MjModel, d: mujoco.MjData, geom: int, clearance: float,
                      skip: set[str] | frozenset[str] = frozenset()) -> tuple[float, str] | None:
    """The first colliding robot geom (not of the world body, not named in ``skip``) closer
    than ``clearance`` (m) to scene geom ``geom`` at ``d``'s kinematics: (distance, name),
    or None when all are clear (a scene's check that an object leaves room for the robot)."""
    fromto = np.zeros(6)
    for g in range(m.ngeom):
        if m.geom_bodyid[g] == 0 or m.geom(g).name in skip or not (m.geom_contype[g] or m.geom_conaffinity[g]):
            continue
        dist = mujoco.mj_geomDistance(m, d, geom, g, 2 * clearance, fromto)
        if dist < clearance:
            return float(dist), m.geom(g).name
    return None


def arm_ik(start: dict[str, float], site: str, pos: np.ndarray, rot: np.ndarray, iters: int = 1500,
           rot_weight: float = 0.3, margin: float = 0.05) -> tuple[dict[str, float], float, float]:
    """Joint angles of the joints named in ``start`` (an arm) that put ``site`` at the pose
    (``pos`` (3,) m, ``rot`` (3, 3)) with the rest of the robot in its stand posture:
    damped least squares from ``start`` (rotation errors weighted ``rot_weight`` m/rad,
    joints kept ``margin`` rad inside their ranges). Returns (angles, position residual
    (m), rotation residual (rad)); an unreachable pose ends with a large residual."""
    from scipy.spatial.transform import Rotation

    m = build_robot_spec().compile()
    d = mujoco.MjData(m)
    d.qpos[:] = stand_qpos(m, posture={**STAND_POSTURE, **start})
    names = list(start)
    jid = [m.joint(n).id for n in names]
    qadr, dadr = m.jnt_qposadr[jid], m.jnt_dofadr[jid]
    lo, hi = m.jnt_range[jid, 0] + margin, m.jnt_range[jid, 1] - margin
    s = m.site(site).id
    pos, rot = np.asarray(pos, float), np.asarray(rot, float)
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    ep = er = np.zeros(3)
    for _ in range(iters):
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        ep = pos - d.site_xpos[s]
        er = Rotation.from_matrix(rot @ d.site_xmat[s].reshape(3, 3).T).as_rotvec()
        if np.linalg.norm(ep) < 1e-6 and np.linalg.norm(er) < 1e-5:
            break
        mujoco.mj_jacSite(m, d, jp, jr, s)
        J = np.vstack([jp[:, dadr], rot_weight * jr[:, dadr]])
        dq = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(6), np.r_[ep, rot_weight * er])
        d.qpos[qadr] = np.clip(d.qpos[qadr] + 0.5 * dq, lo, hi)
    mujoco.mj_kinematics(m, d)
    ep = pos - d.site_xpos[s]
    er = Rotation.from_matrix(rot @ d.site_xmat[s].reshape(3, 3).T).as_rotvec()
    return {n: float(d.qpos[a]) for n, a in zip(names, qadr)}, float(np.linalg.norm(ep)), float(np.linalg.norm(er))


@dataclass
class HandWallConfig(EnvConfig):
    """E1 scene kwargs: ``allowed_contacts`` includes the right hand."""

    allowed_contacts: tuple[str, ...] = ("left_foot", "right_foot", "right_hand")
    wall_friction: float = 0.8

    def __post_init__(self) -> None:
        super().__post_init__()
        check_range("wall_friction", self.wall_friction, 0.01, 5.0)


class HandWallScene(MultiContactBalanceEnv):
    """E1: a vertical support for the right hand at shoulder height (thesis Fig. 6.3)."""

    config_class = HandWallConfig
    description = "E1 scene: right hand against a vertical support at shoulder height"

    def _posture_overrides(self) -> dict[str, float]:
        return dict(E1_RIGHT_ARM)

    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        p, R = _site_pose(E1_RIGHT_ARM, "right_palm_site")
        self.palm_contact = p
        # the wall's +y face touches the palm; 0.4 m wide, from the floor to 1.8 m
        half = np.array([0.2, 0.05, 0.9])
        add_static_box(spec, "hand_wall", half, (p[0], p[1] - half[1], half[2]), friction=self.cfg.wall_friction,
                       rgba=(0.6, 0.55, 0.5, 1))


#: Both palms at the sides of a box in front of the robot (palm sites at (0.30, +-0.18,
#: 0.95) m, facing inwards; inverse kinematics of the palm sites).
E2_ARMS: dict[str, float] = {
    "right_shoulder_pitch": -0.1327, "right_shoulder_roll": 0.2865, "right_shoulder_yaw": -0.6019,
    "right_elbow": 0.9685, "right_wrist_yaw": -0.9709, "right_wrist_pitch": 0.2915,
    "left_shoulder_pitch": -0.1327, "left_shoulder_roll": -0.2865, "left_shoulder_yaw": 0.6019,
    "left_elbow": 0.9685, "left_wrist_yaw": 0.9709, "left_wrist_pitch": 0.2915,
}


#: Both forearms forward, palms at (0.25, +-0.22, 0.90) m (the site's z axis, into the
#: hand, points forward and 40 deg inwards; inverse kinematics of the right palm site,
#: the left arm mirrored): the hands' poses from this one up to 10 cm higher are
#: reachable with every arm joint >= 0.15 rad inside its range (E11's hand step; with
#: the palms of E2_ARMS the shoulder roll reaches its limit 3 cm up).
E11_ARMS: dict[str, float] = {
    "right_shoulder_pitch": -0.5547, "right_shoulder_roll": -0.3182, "right_shoulder_yaw": 1.6525,
    "right_elbow": 0.7015, "right_wrist_yaw": -1.0543, "right_wrist_pitch": 0.6171,
    "left_shoulder_pitch": -0.5547, "left_shoulder_roll": 0.3182, "left_shoulder_yaw": -1.6525,
    "left_elbow": 0.7015, "left_wrist_yaw": 1.0543, "left_wrist_pitch": 0.6171,
}

@dataclass
class BoxLiftConfig(EnvConfig):
    """E2 scene kwargs.

    Attributes:
        box_mass: mass of the box (kg); thesis 12.2 kg (box of bottles).
        box_height: box height (m); its width is the distance between the palms.
        table_friction: friction between box and table.
    """

    box_mass: float = 12.2
    box_height: float = 0.20
    table_friction: float = 0.8
    table_preload: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (0.0 < self.box_mass <= 60.0):
            raise ValueError(f"box_mass={self.box_mass} outside (0, 60] kg")
        check_range("box_height", self.box_height, 0.05, 0.6, "m")
        check_range("table_friction", self.table_friction, 0.01, 5.0)
        check_range("table_preload", self.table_preload, 0.0, 500.0, "N")


class BoxLiftScene(MultiContactBalanceEnv):
    """E2: a box held by both hands on a table (thesis Fig. 6.4)."""

    config_class = BoxLiftConfig
    description = "E2 scene: lift a 12.2 kg box from a table with both hands"

    def _posture_overrides(self) -> dict[str, float]:
        return dict(E2_ARMS)

    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        pl, _ = _site_pose(E2_ARMS, "left_palm_site")
        pr, _ = _site_pose(E2_ARMS, "right_palm_site")
        c = 0.5 * (pl + pr)
        half_w = 0.5 * (pl[1] - pr[1])
        h = self.cfg.box_height
        box = spec.worldbody.add_body(name="box", pos=list(c))
        box.add_freejoint(name="box_free")
        g = box.add_geom(name="box_geom", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.12, half_w, h / 2],
                         rgba=[0.8, 0.6, 0.3, 1])
        g.mass = self.cfg.box_mass
        g.contype, g.conaffinity = 3, 3
        g.friction = [self.cfg.table_friction, 0.005, 0.0001]
        top = c[2] - h / 2 + self.cfg.table_preload
        if getattr(self.cfg, "mode", "table") == "table":
            add_static_box(spec, "table", (0.25, 0.40, top / 2), (c[0] + 0.15, 0.0, top / 2),
                           friction=self.cfg.table_friction, rgba=(0.45, 0.35, 0.25, 1))
        for side in ("left", "right"):
            # the grasp is the weld below; the forearm capsules (radius 4 cm) reach 2.4-3.9 cm
            # into the box's sides in the E2 posture, and their contacts would shove the arms
            # (the hands 4-6 cm off their setpoints while the human still holds the box)
            for body in (f"{side}_forearm", f"{side}_hand"):
                ex = spec.add_exclude()
                ex.bodyname1, ex.bodyname2 = "box", body
            eq = spec.add_equality(name=f"{side}_grasp", type=mujoco.mjtEq.mjEQ_WELD)
            eq.objtype = mujoco.mjtObj.mjOBJ_BODY
            eq.name1, eq.name2 = f"{side}_hand", "box"
            eq.active = True
            eq.solref = [0.004, 1.0]  # a firm grasp (the default 0.02 s lets the box sag ~3 cm)
        self.box_center0 = c

    def _on_reset(self, options) -> None:
        # grasp: weld each hand to the box with the relative pose of this instant
        m, d = self.model, self.data
        mujoco.mj_kinematics(m, d)
        b = m.body("box").id
        for side in ("left", "right"):
            e = m.equality(f"{side}_grasp").id
            h = m.body(f"{side}_hand").id
            R_h = d.xmat[h].reshape(3, 3)
            relpos = R_h.T @ (d.xpos[b] - d.xpos[h])
            qh_inv = np.empty(4)
            mujoco.mju_negQuat(qh_inv, d.xquat[h])
            relq = np.empty(4)
            mujoco.mju_mulQuat(relq, qh_inv, d.xquat[b])
            m.eq_data[e, 0:3] = 0.0  # anchor at body2's origin
            m.eq_data[e, 3:6] = relpos
            m.eq_data[e, 6:10] = relq
            m.eq_data[e, 10] = 1.0  # torque scale
            d.eq_active[e] = 1

    def _task_info(self) -> dict:
        b = self.model.body("box").id
        return {"box_pos": self.data.xpos[b].copy()}
