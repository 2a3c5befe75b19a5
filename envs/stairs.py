"""``wbc_bench/Stairs-v0``: quasi-static stair climbing (thesis 9.1.2, E18, Figs. 9.4-9.6).

A straight staircase in front of the robot: ``n_steps`` steps of ``step_height`` x
``step_depth`` (0.9 m wide), the first riser ``start_gap`` in front of the toes, a top
landing, and a hand rail on the left (a horizontal bar at ``rail_height`` above each
tread's nose line, following the slope). The env gives the reference contact sequence of
:func:`wbc_bench.plans.contact_sequence.stair_climb_sequence` (step-to gait: shift the CoM over
the stance foot, unload and swing the other foot onto the next tread, place it, switch
support, then the other foot) through the trajectory interface with its contact plan
(Table 6.2 + ``TaskTrajectory.support``), which MCB follows; learned agents see the
staircase in the observation key ``stairs`` (3,: the first riser's x relative to the
stance origin, the step height, the step depth), a map of the terrain. It holds no
ground truth (no true CoM position, foot height or count of the steps climbed): the
robot has to localise itself on the map from its sensors.

Arguments (besides :class:`~wbc_bench.envs.base.EnvConfig`)
    ================ ====== ======= =============================================
    name             unit   default meaning
    ================ ====== ======= =============================================
    step_height      m      0.05    riser height (ladder 0.05 ... 0.20)
    step_depth       m      0.28    tread depth (0.20 ... 0.28)
    n_steps          -      3       number of steps (then a landing)
    start_gap        m      0.03    toes to the first riser at the start
    rail_height      m      0.9     hand-rail height above the nose line
    rail_side        -      left    side of the rail
    rail_offset      m      0.5     lateral distance of the rail from the stair axis
    clearance        m      0.05    swing height above the higher tread
    toe_off          rad    0       toe-off inclination of the rear foot in the
                                    reference sequence (0: none; E18: 0.35)
    toe_rise         m      None    extra CoM height of the shift onto the front
                                    foot with toe-off (None: the sequence's default)
    lean             rad    0       forward hip pitch while the upper foot takes the
                                    weight (trunk lean of stair ascent)
    replan           -      True    re-plan the rest of the climb from the measured
                                    feet at each foot's ``shift`` phase
    check_plan       -      True    check the reference plan at reset: whole-body IK
                                    keyframes, static balance, joint torques
    rail_support     -      False   the rail-side hand grips the rail as an extra
                                    support in the reference sequence (E18)
    rail_grasp       -      True    with rail_support: the fingers close around the
                                    rail while the hand grips (a connect constraint
                                    at the palm; False: the palm rests on the rail)
    feet_default     -      True    the reference gives the supporting feet a static
                                    default distribution of the weight (6.108, lever
                                    rule on the CoM target; False: none)
    ik_postures      -      False   the reference gives the keyframe postures as the
                                    null-space posture q_d (Table 6.2), blended
                                    between phases (needs check_plan)
    ================ ====== ======= =============================================

    The treads and the rail have friction 1.0 (``ground_friction`` is the floor's).

Info adds ``steps_climbed`` (both feet on tread k, k = 0 ... n_steps), ``max_step_height``
(m, height of the highest tread both feet stood on), ``success`` (both feet on the top
tread, standing), ``knee_torque_ratio`` (max |tau_knee| / tau_max of the step),
``front_knee_torque_ratio`` (the same for the knee of the upper foot while it stands
on a tread above the other foot, else 0: the quantity of thesis Fig. 9.5) and the
``phase`` name of the reference sequence. Reward (training only): ``alive``, ``upright``
plus ``progress`` = 1 per metre the CoM rises, per second of rise.

With ``toe_off`` > 0 the rear foot rolls onto its toe while the CoM shifts over the front
foot (9.1.2, Fig. 9.6b; MCB's :meth:`~wbc_bench.controllers.mcb.MCB.set_toe_off`).

Before execution (``check_plan``), :meth:`StairsEnv.plan_keyframes` solves the posture
at the end of every phase by whole-body IK on the Pinocchio model (pink; feet as hard
constraints, CoM target, joint ranges) and checks it for static balance and joint
torques with MCB's wrench distribution (:mod:`wbc_bench.plans.keyframes`); the reset ``info``
carries the summary (:meth:`StairsEnv.plan_summary`: ``plan_feasible``,
``plan_first_infeasible``, ``plan_max_tau_ratio``, ``plan_worst``,
``plan_front_knee_ratio``). An infeasible plan is still executed (the ladder needs levels
where the reference fails); the summary says why it is expected to.

With ``rail_support`` the rail-side hand grips the rail as an extra support (phases
``hmove``/``hgrasp``/``hrelease``, :class:`~wbc_bench.plans.contact_sequence.Rail`; MCB's edge
support and support default wrench), palm level (contact normal up: the default load is
vertical) with the fingers forward and outwards. TORO's hands close their fingers around
a hand rail (thesis 2.2: "holding onto a handrail") while its controller still treats the
hand as a unilateral point contact (3.4.3); ``rail_grasp`` models the closed fingers as a
MuJoCo ``connect`` constraint between the palm and the rail, switched on when a grip phase
(``hgrasp``) starts with the palm over the bar (:data:`GRASP_RADIUS` sideways,
:data:`GRASP_HEIGHT` above its top centre line) and off when the unloaded hand moves
away (``hmove``). The palm then cannot slide off the 4 cm bar; the constraint's force is
part of the hand's measured ``contact_wrench`` (MuJoCo's ``cfrc_ext``), so a pull on the
rail shows there, and ``info["rail_grasp"]`` says whether the fingers are closed.

Physics: elliptic friction cones with 2 noslip iterations
(:func:`~wbc_bench.envs.stance.use_exact_friction`): with MuJoCo's soft friction
a stance foot creeps under the sustained tangential loads of a 10-20 s quasi-static
phase (measured: 9.5 deg of yaw in 10 s under the rail hand's forces), which the
contact-based base estimation cannot see.

Version history: v0 — initial version.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces

from wbc_bench.plans.contact_sequence import ContactSequence, Rail, stair_climb_duration, stair_climb_sequence
from wbc_bench.plans.keyframes import Keyframe, stair_keyframes
from wbc_bench.wbc.model import RobotModel
from wbc_bench.wbc.contacts import RectangularContact
from wbc_bench.envs.base import EnvConfig, MultiContactBalanceEnv, check_range, tolerance
from wbc_bench.envs.stance import NOSLIP_ITERATIONS, use_exact_friction
from wbc_bench.envs.scene import add_static_box
from wbc_bench.robots.toro_like import JOINTS
from wbc_bench.plans.trajectory import TaskTrajectory

__all__ = ["StairsConfig", "StairsEnv"]

#: sole extent about the sole site (m), as the robot's foot: x in [-0.08, 0.13]
FOOT_PX = (-0.08, 0.13)
#: the fingers close around the rail only with the palm over the bar: at most this far (m)
#: sideways from its top centre line (the 4 cm bar's half width) ...
GRASP_RADIUS = 0.02
#: ... and at most this high (m) above it (the fingers wrap a bar up to 5 cm below the
#: palm; a level palm on the sloped bar's top rests ~4 cm above its centre line)
GRASP_HEIGHT = 0.05


@dataclass
class StairsConfig(EnvConfig):
    step_height: float = 0.05
    step_depth: float = 0.28
    n_steps: int = 3
    start_gap: float = 0.03
    rail_height: float = 0.9
    rail_offset: float = 0.5
    rail_side: str = "left"
    clearance: float = 0.05
    toe_off: float = 0.0
    toe_rise: float | None = None
    lean: float = 0.0
    replan: bool = True
    check_plan: bool = True
    rail_support: bool = False
    rail_grasp: bool = True
    feet_default: bool = True
    ik_postures: bool = False
    episode_seconds: float | None = None  # default: the reference sequence + 3 s

    def _default_episode_seconds(self) -> float:  # provisional; the env sets it from its reference sequence
        check_range("n_steps", self.n_steps, 1, 10)
        return stair_climb_duration(int(self.n_steps)) + 2.0

    def __post_init__(self) -> None:
        self._auto_length = self.episode_seconds is None
        super().__post_init__()
        if not (0.0 < self.step_height <= 0.3):
            raise ValueError(f"step_height={self.step_height} outside (0, 0.3] m")
        if not (0.22 <= self.step_depth <= 0.5):
            raise ValueError(f"step_depth={self.step_depth} outside [0.22, 0.5] m (the foot is 0.21 m long)")
        if not (1 <= int(self.n_steps) <= 10):
            raise ValueError(f"n_steps={self.n_steps} outside [1, 10]")
        if self.ik_postures and not self.check_plan:
            raise ValueError("ik_postures needs check_plan=True (the postures come from the plan's keyframes)")
        check_range("rail_height", self.rail_height, 0.5, 1.5, "m")
        if not (0.3 <= self.rail_offset <= 0.8):
            raise ValueError(f"rail_offset={self.rail_offset} outside [0.3, 0.8] m")
        if self.rail_side not in ("left", "right"):
            raise ValueError(f"rail_side={self.rail_side!r}; valid: 'left', 'right'")
        if not (0.0 <= self.toe_off <= 0.6):
            raise ValueError(f"toe_off={self.toe_off} rad outside [0, 0.6]")
        hand = f"{self.rail_side}_hand"
        if self.rail_support and hand not in self.allowed_contacts:  # the hand on the rail is no fall
            self.allowed_contacts = tuple(self.allowed_contacts) + (hand,)
        if not (0.0 <= self.lean <= 0.5):
            raise ValueError(f"lean={self.lean} rad outside [0, 0.5]")
        if self.toe_rise is not None and not (0.0 <= self.toe_rise <= 0.2):
            raise ValueError(f"toe_rise={self.toe_rise} m outside [0, 0.2]")
        if not (0.0 <= self.start_gap <= 0.3) or not (0.0 < self.clearance <= 0.2):
            raise ValueError("start_gap must be in [0, 0.3] m and clearance in (0, 0.2] m")


class StairsEnv(MultiContactBalanceEnv):
    """Climb a straight staircase quasi-statically (thesis 9.1.2)."""

    config_class = StairsConfig
    _grasp_eq = -1  # the rail_grasp equality (-1: none)
    description = "quasi-static stair climbing with a hand rail: step-to contact sequence (thesis 9.1.2, E18)"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        m = self.model
        # quasi-static stance phases of 10 s and more: without noslip MuJoCo's soft friction
        # lets a stance foot creep (measured: 9.5 deg of yaw in 10 s under the rail hand's
        # forces, which the base estimation cannot see); elliptic cones + 2 noslip iterations
        # (the frictional impedance of the other scenes, impratio 100 without noslip, made
        # MCB+ fall on the third of three 18 cm steps with the rail: measured)
        use_exact_friction(m, noslip_iterations=NOSLIP_ITERATIONS)
        self._sole = {n: m.site(self.robot_spec.contact(n).site).id for n in ("left_foot", "right_foot")}
        self._climbed = 0
        self._com_z0 = 0.0
        self._knees = np.array([j for j, jt in enumerate(JOINTS) if jt.name.endswith("knee")])
        self._knee_of = {f: next(j for j, jt in enumerate(JOINTS) if jt.name == f.replace("foot", "knee"))
                         for f in ("left_foot", "right_foot")}
        self.sequence: ContactSequence | None = None
        self._keyframes: list[Keyframe] | None = None
        self._kf_model: RobotModel | None = None
        if getattr(self.cfg, "_auto_length", False):  # the reference sequence + 3 s
            scratch = mujoco.MjData(self.model)
            mujoco.mj_resetDataKeyframe(self.model, scratch, self._key_stand)
            mujoco.mj_forward(self.model, scratch)
            self.cfg.episode_seconds = self._build_sequence(scratch).duration + 3.0
            self.max_steps = int(round(self.cfg.episode_seconds / self.dt))

    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        c = self.cfg
        self.first_riser_x = FOOT_PX[1] + c.start_gap
        w = 0.45
        for k in range(1, int(c.n_steps) + 1):
            x0 = self.first_riser_x + (k - 1) * c.step_depth
            depth = c.step_depth if k < c.n_steps else c.step_depth + 0.6  # top landing
            h = k * c.step_height
            add_static_box(spec, f"step{k}", (depth / 2, w, h / 2), (x0 + depth / 2, 0.0, h / 2),
                           rgba=(0.55, 0.52, 0.48, 1))
        # hand rail: a bar along the stair slope at rail_height above the nose line
        y = (1 if c.rail_side == "left" else -1) * c.rail_offset  # beside the 0.9 m wide treads
        L = c.n_steps * c.step_depth
        slope = math.atan2(c.n_steps * c.step_height, L)
        x_mid = self.first_riser_x + L / 2 - 0.2
        # the nose line z = h (1 + (x - x_riser) / depth) at the bar's middle, which sits 0.2 m
        # behind the flight's middle: its height follows the slope there, so the bar is
        # rail_height above the nose line along its whole length
        z_mid = c.rail_height + c.step_height * (1.0 + (x_mid - self.first_riser_x) / c.step_depth)
        half = 0.5 * math.hypot(L + 0.6, c.n_steps * c.step_height)
        q = np.zeros(4)
        mujoco.mju_axisAngle2Quat(q, np.array([0.0, 1.0, 0.0]), -slope)
        add_static_box(spec, "rail", (half, 0.02, 0.02), (x_mid, y, z_mid), quat=tuple(q), rgba=(0.4, 0.4, 0.45, 1))
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, q)
        R = R.reshape(3, 3)
        # palm level on the rail (z up: the closed fingers carry the load's share along the
        # sloped bar; a palm normal along the bar's top-face normal, tilted back by the
        # slope, makes the default load push the robot backwards: 53 N of 100 N on 18 cm
        # steps), fingers forward and outwards at 45 deg: the forearm comes from inside
        # (fingers along the rail put the forearm onto it; fingers across it need a
        # shoulder adduction beyond the joint range)
        out = np.array([0.0, 1.0 if c.rail_side == "left" else -1.0, 0.0])
        fx = np.array([1.0, 0.0, 0.0]) + out
        fx /= np.linalg.norm(fx)
        up = np.array([0.0, 0.0, 1.0])
        palm = np.column_stack([fx, np.cross(up, fx), up])
        self._rail = dict(origin=np.array([x_mid, y, z_mid]) + 0.02 * R[:, 2], direction=R[:, 0].copy(), rot=palm)
        if c.rail_support and c.rail_grasp:  # the closed fingers: palm point held on the rail
            eq = spec.add_equality(name="rail_grasp", type=mujoco.mjtEq.mjEQ_CONNECT)
            eq.objtype = mujoco.mjtObj.mjOBJ_BODY
            eq.name1, eq.name2 = self.robot_spec.contact(f"{c.rail_side}_hand").body, "world"
            eq.active = False
            eq.solref = [0.01, 1.0]

    # ------------------------------------------------------------------ task
    def _on_reset(self, options: dict[str, Any] | None) -> None:
        mujoco.mj_forward(self.model, self.data)
        self.sequence = self._build_sequence(self.data)
        self._com_z0 = float(self.data.sensordata[self._com_sl][2])
        self._climbed = 0
        self._keyframes = None
        self._q_reset = self.data.qpos.copy()
        self._grasp_eq = -1
        if self.cfg.rail_support and self.cfg.rail_grasp:
            self._grasp_eq = self.model.equality("rail_grasp").id
            self.data.eq_active[self._grasp_eq] = 0
        self._reset_plan_info = self.plan_summary() if self.cfg.check_plan else {}
        if self.cfg.ik_postures:
            self._set_postures(self.sequence)

    def _set_postures(self, seq: ContactSequence) -> None:
        """Give ``seq`` the keyframe postures of the plan checked at reset (by phase name)."""
        kfs = self.plan_keyframes()
        seq.postures = {k.phase: k.ik.q[7:].copy() for k in kfs}
        seq.posture_joints = self._kf_model.joint_names

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = super().reset(seed=seed, options=options)
        info.update(self._reset_plan_info)
        return obs, info

    def plan_keyframes(self) -> list[Keyframe]:
        """Keyframes of the reference climb planned at reset: the whole-body IK posture at
        the end of every phase and its static check (balance, joint torques), see
        :func:`wbc_bench.plans.keyframes.stair_keyframes` (9.1.2: the planner checks static
        balance and joint limits before MCB executes the motion). Computed once per reset."""
        if self._keyframes is None:
            if self._kf_model is None:
                self._kf_model = RobotModel(spec=self.robot_spec)
                self._kf_model.bind_mujoco(self.model)
            rm = self._kf_model
            rots = self._plan_args[0]  # the soles' orientations at reset (the plan's)
            self._keyframes = stair_keyframes(self.sequence, rm, rm.q_from_mujoco(self._q_reset), rots)
        return self._keyframes

    def plan_summary(self) -> dict[str, Any]:
        """The checks of :meth:`plan_keyframes` in a few numbers (reset ``info`` when
        ``check_plan``): ``plan_feasible`` (every keyframe reached by the IK, statically
        balanced and within the torque limits), ``plan_first_infeasible`` (phase name or
        ""), ``plan_max_tau_ratio`` and ``plan_worst`` ("phase:joint"), and
        ``plan_front_knee_ratio``: the largest static |tau|/tau_max of the knee of a
        supporting foot that stands a tread above the other (the quantity of Fig. 9.5,
        thesis 96 % without and 76 % with toe-off on 18 cm x 28 cm steps)."""
        kfs = self.plan_keyframes()
        bad = [k for k in kfs if not k.feasible]
        worst = max(kfs, key=lambda k: k.static.max_tau_ratio)
        front = 0.0
        for k in kfs:
            for f in k.support:
                other = [p for n, p in k.feet.items() if n != f]
                if f in k.feet and other and k.feet[f][2] > other[0][2] + 0.5 * self.cfg.step_height:
                    front = max(front, float(k.static.tau_ratio[self._knee_of[f]]))
        return {"plan_feasible": not bad, "plan_first_infeasible": bad[0].phase if bad else "",
                "plan_max_tau_ratio": worst.static.max_tau_ratio,
                "plan_worst": f"{worst.phase}:{worst.static.worst_joint}", "plan_front_knee_ratio": front}

    def _build_sequence(self, d: mujoco.MjData) -> ContactSequence:
        """The reference contact sequence from the stance in ``d`` (kinematics computed)."""
        m, c = self.model, self.cfg
        feet = {n: d.site_xpos[s].copy() for n, s in self._sole.items()}
        rots = {n: d.site_xmat[s].reshape(3, 3).copy() for n, s in self._sole.items()}
        com = d.sensordata[self._com_sl].copy()
        hands = {n: d.site_xpos[m.site(self.robot_spec.contact(n).site).id].copy() for n in ("left_hand", "right_hand")}
        rail = Rail(f"{c.rail_side}_hand", **self._rail) if c.rail_support else None
        foot = self.robot_spec.contact("left_foot")
        model = RectangularContact(foot.px[0], foot.px[1], foot.py[0], foot.py[1], foot.mu, foot.f_min)
        self._plan_args = (rots, com, self.first_riser_x, c.step_height, c.step_depth, int(c.n_steps), FOOT_PX)
        self._plan_kw = dict(foot_model=model, mass=float(m.body_subtreemass[m.body(self.robot_spec.base_body).id]),
                             clearance=c.clearance, toe_off=c.toe_off, toe_rise=c.toe_rise, lean=c.lean,
                             hip_rot0=d.xmat[m.body(self.robot_spec.base_body).id].reshape(3, 3).copy()
                             if c.lean > 0 else None,
                             h_com=float(com[2] - np.mean([p[2] for p in feet.values()])), rail=rail,
                             feet_default=c.feet_default)
        self._phase_k = 0
        return stair_climb_sequence(feet, *self._plan_args, carried=hands, **self._plan_kw)

    def _replan(self, k_phase: int) -> None:
        """Re-plan the rest of the climb from the measured feet when a foot's ``shift``
        phase begins (9.1.2: the planner updates its plan after each step): the CoM
        targets refer to where the stance foot landed, not where it was planned to."""
        ph = self.sequence.phases[k_phase]
        step, foot = int(ph.name[5:ph.name.index("_")]), ph.name.split("_", 1)[1]
        j = 0 if foot == "right_foot" else 1
        if (step, j) == (1, 0):
            return
        d = self.data
        feet = {n: d.site_xpos[s].copy() for n, s in self._sole.items()}
        hand0 = None
        if self.cfg.rail_support:  # the grip the hand holds (planned: its palm presses into the rail)
            hand0 = d.site_xpos[self.model.site(self.robot_spec.contact(f"{self.cfg.rail_side}_hand").site).id].copy()
        new = stair_climb_sequence(feet, *self._plan_args, resume=(step, j), t0=ph.t0, com_start=ph.com_from,
                                   hand0=hand0, **self._plan_kw)
        old = self.sequence
        self.sequence = dataclasses.replace(old, phases=old.phases[:k_phase] + new.phases)

    def trajectory(self, t: float | None = None) -> TaskTrajectory:
        """Table 6.2 + contact plan of the reference climb at time ``t`` (default: now)."""
        return self.sequence.trajectory(self.data.time if t is None else t)

    def _tread_of(self, p: np.ndarray) -> int:
        """Index k of the tread under the sole-site position p (0: the floor)."""
        c = self.cfg
        k = int(math.floor((p[0] - self.first_riser_x) / c.step_depth)) + 1
        k = max(0, min(int(c.n_steps), k))
        return k if abs(p[2] - k * c.step_height) < 0.02 else -1

    def _extra_obs_spaces(self) -> dict[str, spaces.Box]:
        return {"stairs": spaces.Box(-np.inf, np.inf, (3,), np.float64)}

    def _extra_obs(self) -> dict[str, np.ndarray]:
        c = self.cfg
        return {"stairs": np.array([self.first_riser_x - self.stance_origin[0], c.step_height, c.step_depth])}

    def _task_info(self) -> dict[str, Any]:
        d = self.data
        k_ph, ph = self.sequence.phase_at(d.time + self.dt)  # the phase of the next tick
        if k_ph != self._phase_k:
            self._phase_k = k_ph
            if self.cfg.replan and ph.name.startswith("shift"):
                self._replan(k_ph)
            if self._grasp_eq >= 0:
                self._update_grasp(ph.name)
        ks = [self._tread_of(d.site_xpos[s]) for s in self._sole.values()]
        if ks[0] == ks[1] and ks[0] > self._climbed:
            self._climbed = ks[0]
        tau = d.actuator_force[self._knees]
        _, ph = self.sequence.phase_at(d.time)
        # the knee of the upper foot while the feet stand on different treads (Fig. 9.5)
        zl, zr = (d.site_xpos[self._sole[f]][2] for f in ("left_foot", "right_foot"))
        front = 0.0
        upper = "left_foot" if zl > zr else "right_foot"
        if abs(zl - zr) > 0.5 * self.cfg.step_height and ks[0 if upper == "left_foot" else 1] >= 1:
            j = self._knee_of[upper]
            front = float(abs(d.actuator_force[j]) / self.tau_max[j])
        return {
            "steps_climbed": self._climbed,
            "max_step_height": self._climbed * self.cfg.step_height,
            "success": self._climbed == int(self.cfg.n_steps),
            "knee_torque_ratio": float(np.max(np.abs(tau) / self.tau_max[self._knees])),
            "front_knee_torque_ratio": front,
            "phase": ph.name,
            "rail_grasp": bool(self._grasp_eq >= 0 and self.data.eq_active[self._grasp_eq]),
        }

    def _update_grasp(self, phase: str) -> None:
        """Close the fingers around the rail when a grip phase starts with the palm over the
        bar (within :data:`GRASP_RADIUS` sideways and :data:`GRASP_HEIGHT` above its top
        centre line; the palm point is held where it is), open them when the hand moves
        (``hmove``: after ``hrelease`` unloaded it)."""
        m, d, e = self.model, self.data, self._grasp_eq
        if phase.startswith("hmove"):
            d.eq_active[e] = 0
        elif phase.startswith("hgrasp") and not d.eq_active[e]:
            hand = self.robot_spec.contact(f"{self.cfg.rail_side}_hand")
            p = d.site_xpos[m.site(hand.site).id]
            o, u = self._rail["origin"], self._rail["direction"]
            r = p - o
            side = np.cross(np.array([0.0, 0.0, 1.0]), u)  # horizontal, across the bar
            side /= np.linalg.norm(side)
            up = np.cross(u, side)  # across the bar, upwards
            if abs(float(r @ side)) <= GRASP_RADIUS and -GRASP_RADIUS <= float(r @ up) <= GRASP_HEIGHT:
                b = m.body(hand.body).id
                m.eq_data[e, 0:3] = d.xmat[b].reshape(3, 3).T @ (p - d.xpos[b])  # in the hand body
                m.eq_data[e, 3:6] = p  # in the world
                d.eq_active[e] = 1

    def _reward_terms(self, info: dict[str, Any]) -> dict[str, float]:
        """``alive`` and ``upright`` as the base env, ``progress``: CoM height gained since
        reset (m) x dt — 1 per metre and second (training only)."""
        base = super()._reward_terms(info)
        return {"alive": base["alive"], "upright": base["upright"],
                "progress": self.dt * (float(info["com_pos"][2]) - self._com_z0)}
