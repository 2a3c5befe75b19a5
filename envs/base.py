"""The base environment of every balance category: :class:`MultiContactBalanceEnv`.

It owns scene assembly (MjSpec), robot spawn, sensors, observation and action spaces,
termination (fall), the per-step ``info`` with the physical quantities that scorers
need, seeding and rendering (like Gymnasium's ``MujocoEnv``). A category env overrides
:meth:`_add_scene_objects` (scene), :meth:`_on_reset` (sample its task) and
:meth:`_before_substep` (perturbations), and extends :class:`EnvConfig`.

Physics and time
    dt_physics = 1 ms (MuJoCo ``implicitfast``). ``control="torque"``: one physics step
    per action (1 kHz); ``control="pd"``: ``frame_skip`` (default 20, i.e. 50 Hz)
    physics steps per action. ``metadata["render_fps"]`` is 1 / dt (1000 or 50), one
    rendered frame per step.

Each physics step is ``mj_step2`` (actuation, constraint forces, acceleration sensors,
integration) followed by ``mj_step1`` (kinematics, position/velocity sensors of the new
state). So after a step the joint encoders, IMU orientation/gyro and privileged state
belong to the new instant t+dt, while the force/torque sensors, accelerometer and joint
torque sensors report the instant t at which the action was applied — what a real robot
measures. ``info`` reports the contact wrenches of that same instant t.

Observation (``Dict``; ``flat_obs=True`` gives one ``Box`` in this key order; shapes of the
default TORO-like robot, another ``robot`` has its own joint counts)
    ======================  =====  ==============================================
    key                     shape  content
    ======================  =====  ==============================================
    ``joint_pos``           (27,)  encoders, 25 torque joints then 2 neck joints (rad)
    ``joint_vel``           (27,)  joint velocities (rad/s)
    ``joint_torque``        (25,)  measured joint torques (Nm)
    ``imu_quat``            (4,)   chest IMU orientation (w, x, y, z), world frame
    ``imu_gyro``            (3,)   chest IMU angular velocity, IMU frame (rad/s)
    ``imu_acc``             (3,)   chest IMU specific force, IMU frame (m/s^2)
    ``left_foot_ft``        (6,)   ankle F/T sensor (force N, torque Nm), sensor frame
    ``right_foot_ft``       (6,)
    ``base_pos`` ...        (3,)   privileged (``privileged=True``): pelvis position,
                                   ``base_quat`` (4,), ``base_linvel``/``base_angvel``
                                   (3,) in the world frame
    ======================  =====  ==============================================

The observation space's bounds are the sensors' full-scale ranges, where a reading
saturates (:data:`SENSOR_FULL_SCALE`): joint angles +-2 pi, joint torques +-tau_max, the
quaternions +-1, gyro +-2000 deg/s, accelerometer +-16 g, F/T force +-5 m g and torque
+-0.5 m g N m; joint velocities and the privileged positions and velocities are unbounded.

Action (``Box(-1, 1, (n,))``, the robot's torque joints in order, ``env.robot.joints``; TORO-like:
:data:`wbc_bench.robots.toro_like.JOINTS`, n = 25)
    ``torque``: tau = a * tau_max. ``pd``: joint targets q_nom + a * s tracked by a
    fixed-gain PD (``pd_kp``/``pd_kd``, clamped at tau_max) at 1 kHz; the PD runs as MuJoCo
    actuator gains/biases. By default s is each joint's torque authority,
    s = min(tau_max / kp, :data:`PD_ACTION_SCALE_MAX`) (:func:`pd_action_scales`): a = +-1
    commands the offset at which the PD's static torque reaches tau_max (legs 0.017-0.05
    rad), so the whole action range is usable and no exploration noise saturates every
    joint; ``pd_action_scale=<rad>`` sets one s for every joint. ``env.action_scale`` is
    the vector s (torque mode: tau_max). Its default gains follow from the robot's
    gravity loads in the stand posture (:func:`default_pd_gains`): a zero action holds the
    nominal posture. Out-of-range values are clipped and counted
    (``info["n_clipped"]``); NaN/inf or a wrong shape raises ``ValueError``, a dtype that
    is not real (bool, complex) ``TypeError``.

Termination and truncation
    terminated when the robot falls: the pelvis drops below ``fall_height`` (m) or a robot
    geom that is not an allowed contact touches the ground; and when the physics
    diverges: MuJoCo's instability checks (NaN, inf or huge joint positions, velocities or
    accelerations) reset its state to the model's default and carry on, which the env
    detects from the clock (``info["diverged"]``, ``info["divergence"]`` names the
    offending DoF; ``fallen`` is False then: the state is no longer the robot's).
    truncated after ``episode_seconds`` of simulated time. The final step's
    ``info["termination_reason"]`` is ``"fallen"``, ``"diverged"`` or ``"time_limit"``.
    The env truncates itself (instead of Gymnasium's ``TimeLimit``) because its steps
    last 1 ms or 20 ms depending on ``control``. ``step()`` before ``reset()`` raises
    ``gymnasium.error.ResetNeeded``; a pickled or deep-copied env is rebuilt from its
    kwargs (``EzPickle``) and must be reset.

Info (every step; ``info_level="minimal"`` keeps only the scalars and CoM/base keys)
    ``time`` (s), ``com_pos``/``com_vel`` (3,), ``base_pos`` (3,), ``base_quat`` (4,),
    ``contact_wrench`` (k, 6) measured wrench the environment exerts on the robot at each
    of the k frames of ``env.contact_frame_names`` (world-aligned at the frame),
    ``contact_wrench_local`` (k, 6) the same in each contact frame, ``contact_pos`` (k, 3)
    the frame positions (at the instant of the new state), ``cop``
    (k, 2) CoP in each frame (0 when unloaded), ``contact_active`` (k,) f_z >= 5 N, ``fallen``, ``tau`` (25,) applied
    torques, ``tau_ratio_max`` (max |tau|/tau_max over the step's physics steps),
    ``energy_abs`` (int |tau . qdot| dt over the step, J), ``energy_in`` (int qdot^T tau dt
    over the step, J: the energy the controller injects), ``n_clipped``, ``clip_count``
    (cumulative), ``diverged``, and ``reward_<term>`` for each reward term.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from wbc_bench.jit import kernel
from wbc_bench.envs.physics import (PhysicsQuantities, any_bad_contact_pair, contact_wrenches_kernel,
                               local_wrenches_and_cop_kernel)
from wbc_bench.robots.catalog import DEFAULT_ROBOT, Robot, get_robot
from wbc_bench.robots.toro_like import RobotParams
from wbc_bench.wbc.robot_spec import RobotSpec
from wbc_bench.envs.scene import build_scene, finalize_scene
from wbc_bench.envs.hardware import hardware_profile

_DSBL_SENSOR = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)

__all__ = ["EnvConfig", "MultiContactBalanceEnv", "tolerance", "check_range", "default_pd_gains",
           "pd_gains_from_loads", "pd_joint_loads", "PDJointLoad"]

#: Sensor noise standard deviations at ``sensor_noise=1`` (realistic for TORO-class
#: hardware: link-side encoders, torque sensors, a tactical-grade IMU, ankle F/T).
SENSOR_NOISE_STD: dict[str, float] = {
    "joint_pos": 1e-4,  # rad
    "joint_vel": 5e-3,  # rad/s
    "joint_torque": 0.2,  # Nm
    "imu_quat": 1e-3,  # rad (small-angle perturbation)
    "imu_gyro": 3e-3,  # rad/s
    "imu_acc": 0.03,  # m/s^2
    "left_foot_ft": 1.0,  # N (torque components: 0.1 x this, Nm)
    "right_foot_ft": 1.0,
}


#: Full-scale ranges of the simulated sensors: a reading saturates there (MuJoCo's sensor
#: ``cutoff``, set by the env), and they are the observation space's bounds. The encoders
#: read +-2 pi (every joint's range lies within +-pi; MuJoCo's soft joint limits let a
#: falling robot's wrist overshoot its 3 rad limit by 0.4 rad); a
#: MEMS-class IMU saturates at +-2000 deg/s and +-16 g; the ankle F/T sensors are sized for
#: the robot: force +-5 m g per axis, torque +-5 m g x 0.1 m. The measured joint torques are
#: bounded by the motors' limits (+-tau_max, the actuators' force range). Joint velocities
#: have no physical bound in the model and keep +-inf (as do privileged positions and
#: velocities).
SENSOR_FULL_SCALE: dict[str, float] = {
    "joint_pos": 2.0 * math.pi,  # rad
    "imu_gyro": math.radians(2000.0),  # rad/s
    "imu_acc": 16.0 * 9.80665,  # m/s^2
    "ft_force_body_weights": 5.0,  # x m g (N)
    "ft_torque_arm": 0.1,  # m: torque full scale = force full scale x this
}


def tolerance(x: float, bound: float, margin: float) -> float:
    """dm_control-style shaping: 1 for |x| <= bound, Gaussian decay to 0.1 at bound + margin.

    Same as ``dm_control.utils.rewards.tolerance(x, (-bound, bound), margin, "gaussian")``
    for a scalar (tested), written with ``math`` because it runs every step.
    """
    d = max(0.0, abs(x) - bound) / margin
    return math.exp(-0.5 * (d * 2.1459660262893472) ** 2)  # value 0.1 at d = 1


_tolerance = kernel(tolerance)  # its compiled twin, for the step kernels


@kernel
def _stance_shaping(quat, site_xpos, foot_sites, com):  # pragma: no cover - compiled
    """(upright, com_centred) tolerances of :meth:`MultiContactBalanceEnv._reward_terms`:
    the pelvis tilt 2 asin |(q_x, q_y)| (0.1 rad bound, 0.5 margin) and the horizontal
    distance of the CoM to the feet midpoint (3 cm bound, 10 cm margin)."""
    tilt = 2.0 * math.asin(min(1.0, math.hypot(quat[1], quat[2])))
    a, b = foot_sites[0], foot_sites[1]
    ex = com[0] - 0.5 * (site_xpos[a, 0] + site_xpos[b, 0])
    ey = com[1] - 0.5 * (site_xpos[a, 1] + site_xpos[b, 1])
    return _tolerance(tilt, 0.1, 0.5), _tolerance(math.hypot(ex, ey), 0.03, 0.10)


@kernel
def _energy_flow(F, V, inv_tau_max):  # pragma: no cover - compiled
    """Over a step's physics steps (rows): sum tau^T qdot, sum |tau|^T |qdot| and the
    largest |tau| / tau_max."""
    e_in = 0.0
    e_abs = 0.0
    ratio = 0.0
    for i in range(F.shape[0]):
        for j in range(F.shape[1]):
            f, v = F[i, j], V[i, j]
            e_in += f * v
            e_abs += abs(f) * abs(v)
            r = abs(f) * inv_tau_max[j]
            if r > ratio or r != r:
                ratio = r
    return e_in, e_abs, ratio


@kernel
def _fill_info(sd, src, W, site_xmat, site_xpos, frame_site, tau, f_threshold, full, buf):  # pragma: no cover
    """The numbers of one step's ``info`` in one fresh buffer (the dict holds views):
    ``sd[src]`` (CoM position and velocity, base position and quaternion), then if
    ``full``: the contact wrenches W (k, 6), rotated into the contact frames, the frames'
    positions, their CoP (p_x = -tau_y / f_z, p_y = tau_x / f_z; 0 where f_z <
    f_threshold), the joint torques."""
    n = src.shape[0]
    for i in range(n):
        buf[i] = sd[src[i]]
    if not full:
        return
    k = W.shape[0]
    o_w, o_l = n, n + 6 * k
    o_p = o_l + 6 * k
    o_c = o_p + 3 * k
    o_t = o_c + 2 * k
    for i in range(k):
        s = frame_site[i]
        for j in range(6):
            buf[o_w + 6 * i + j] = W[i, j]
        for j in range(3):
            buf[o_p + 3 * i + j] = site_xpos[s, j]
    local_wrenches_and_cop_kernel(W, site_xmat, frame_site, f_threshold, buf[o_l:o_p].reshape(k, 6),
                                  buf[o_c:o_t].reshape(k, 2))
    for j in range(tau.shape[0]):
        buf[o_t + j] = tau[j]


@kernel
def _apply_action(a, scale, offset, ctrl, prev):  # pragma: no cover - compiled
    """ctrl = clip(a, -1, 1) * scale + offset. Returns (sum of squares of the clipped
    action, sum of squares of its change from ``prev``, number of clipped entries) and
    stores the clipped action in ``prev``; the first sum is NaN/inf if ``a`` is not finite
    (then neither ctrl nor prev is written)."""
    sq = 0.0
    for i in range(a.shape[0]):
        sq += a[i] * a[i]
    if not math.isfinite(sq):
        return sq, 0.0, 0
    n_out = 0
    if sq > 1.0:
        sq = 0.0
        for i in range(a.shape[0]):
            x = a[i]
            if x > 1.0 or x < -1.0:
                n_out += 1
                x = 1.0 if x > 1.0 else -1.0
            sq += x * x
    rate = 0.0
    for i in range(a.shape[0]):
        x = a[i]
        x = 1.0 if x > 1.0 else (-1.0 if x < -1.0 else x)
        ctrl[i] = x * scale[i] + offset[i]
        rate += (x - prev[i]) * (x - prev[i])
        prev[i] = x
    return sq, rate, n_out


@kernel
def _step_numbers(sd, src, W, site_xmat, site_xpos, frame_site, tau, f_threshold, full, buf, active,
                  F, V, inv_tau_max, with_energy, foot_sites, geom, bad_pair):  # pragma: no cover - compiled
    """Everything numeric of one step's ``info`` and reward in one call: the info buffer
    (:func:`_fill_info`) and the contacts' activity (f_z >= f_threshold), the energy flow
    and torque ratio over the step's physics steps (:func:`_energy_flow`, if
    ``with_energy``), the stance shaping of the reward (:func:`_stance_shaping`) and
    whether a forbidden robot geom touches the ground (contact geom pairs in ``bad_pair``).
    Returns (e_in, e_abs, ratio, upright, centred, forbidden)."""
    _fill_info(sd, src, W, site_xmat, site_xpos, frame_site, tau, f_threshold, full, buf)
    if full:
        k = W.shape[0]
        o = 13 + 6 * k
        for i in range(k):
            active[i] = buf[o + 6 * i + 2] >= f_threshold
    e_in = e_abs = ratio = 0.0
    if with_energy:
        e_in, e_abs, ratio = _energy_flow(F, V, inv_tau_max)
    upright, centred = _stance_shaping(buf[9:13], site_xpos, foot_sites, buf[0:3])
    return e_in, e_abs, ratio, upright, centred, any_bad_contact_pair(geom, bad_pair)


@kernel
def _after_constraints(force, vel, F, V, full, cfrc_ext, frame_body, com, site_xpos, frame_site, W):  # pragma: no cover
    """Right after a one-physics-step action's constraint forces: its actuator forces and
    velocities into F[0], V[0] and (``full``) the contact wrenches of that instant
    (:func:`wbc_bench.envs.physics.contact_wrenches_kernel`)."""
    for j in range(force.shape[0]):
        F[0, j] = force[j]
        V[0, j] = vel[j]
    if full:
        contact_wrenches_kernel(cfrc_ext, frame_body, com, site_xpos, frame_site, W)


def check_range(name: str, value: float, lo: float, hi: float, unit: str = "") -> None:
    """Raise ``ValueError`` naming the kwarg, its value and the allowed range [lo, hi]
    unless ``value`` is a finite number in it (NaN fails: checked positively)."""
    u = f" {unit}" if unit else ""
    if isinstance(value, bool) or not (isinstance(value, (int, float, np.integer, np.floating))
                                       and math.isfinite(value) and lo <= value <= hi):
        raise ValueError(f"{name}={value}{u} outside [{lo}, {hi}]{u}")


#: PD gain groups of the TORO-like robot's joints (:data:`wbc_bench.robots.toro_like.JOINTS` ``group``; a
#: robot's own: ``env.robot.groups``).
PD_GROUPS: tuple[str, ...] = ("leg", "torso", "arm", "wrist")
#: Sag angle (rad) at which the default pd-mode PD reaches a joint's gravity load
#: (:func:`pd_gains_from_loads`).
PD_SAG = 0.05
#: Damping ratio of the default pd-mode gains at each group's largest reflected inertia.
PD_DAMPING_RATIO = 1.0
#: Largest default pd-mode action scale (rad): joints whose torque authority tau_max / kp
#: exceeds it (weakly loaded torso, arm and wrist joints) move at most this far per unit action.
PD_ACTION_SCALE_MAX = 0.5
_G = 9.81


def pd_action_scales(tau_max: np.ndarray, kp: np.ndarray, scale: float | None = None) -> np.ndarray:
    """Joint-target offsets (rad) of a pd-mode action a = 1, per joint.

    ``scale`` given: that offset for every joint. ``None``: each joint's torque authority
    s_j = min(tau_max_j / kp_j, :data:`PD_ACTION_SCALE_MAX`), the offset from the held
    posture at which the PD's static torque kp (q_target - q) reaches tau_max. With the
    default gains: legs 0.017 (hip yaw, ankle roll), 0.037 (ankle pitch), 0.05 rad (hip
    pitch/roll, knee); torso 0.5; arms 0.2-0.5; wrists 0.5 rad. An offset beyond it only
    saturates the joint at rest, so a = +-1 spans the torque range the PD can reach.
    """
    tau_max, kp = np.asarray(tau_max, float), np.asarray(kp, float)
    if scale is not None:
        return np.full(tau_max.shape, float(scale))
    return np.minimum(tau_max / kp, PD_ACTION_SCALE_MAX)


@dataclass(frozen=True)
class PDJointLoad:
    """The gravity load of one joint in the stand posture (:func:`pd_gains_from_loads`).

    ``mass`` (kg) is what the joint carries, ``lever`` (m) the distance of that mass's
    CoM from the joint axis, ``inertia`` (kg m^2) its inertia about the axis plus the
    joint's armature, ``torque`` = min(mass g lever, tau_max) (Nm)."""

    group: str
    mass: float
    lever: float
    inertia: float
    torque: float


def pd_joint_loads(model: mujoco.MjModel, data: mujoco.MjData, joints: Any, base_body: str,
                   support_bodies: tuple[str, ...]) -> dict[str, PDJointLoad]:
    """Per joint, the load it carries in the posture of ``data`` (after ``mj_forward``).

    ``joints``: objects with ``name``, ``group`` and ``tau_max`` (e.g.
    :data:`~wbc_bench.robots.toro_like.JOINTS`); ``support_bodies``: the bodies that stand
    on the ground (the soles' bodies), each carrying an equal share of the weight.

    A joint whose distal subtree holds no support body (an arm) carries that subtree:
    its mass ``body_subtreemass`` at its CoM ``subtree_com``. A joint between the ground
    and the base (a leg) carries the weight that enters through its k support bodies,
    k/n of the whole robot (n support bodies), less its own distal subtree: mass
    k/n M - m_sub at CoM (k/n M c - m_sub c_sub) / (k/n M - m_sub), inertia
    k/n I_robot - I_sub about the axis. ``lever`` is the distance of that CoM from the
    joint axis (``xanchor``, ``xaxis``), ``inertia`` adds the joint's armature.
    """
    m, d = model, data
    root = m.body(base_body).id
    parent = m.body_parentid

    def subtree(b: int) -> list[int]:
        out = []
        for k in range(1, m.nbody):
            x = k
            while x > 0 and x != b:
                x = parent[x]
            if x == b:
                out.append(k)
        return out

    def axis_inertia(bodies: list[int], a: np.ndarray, p: np.ndarray) -> float:
        tot = 0.0
        for b in bodies:
            R = d.ximat[b].reshape(3, 3)
            r = d.xipos[b] - p
            rp = r - a * (r @ a)
            tot += float(m.body_inertia[b] @ (R.T @ a) ** 2 + m.body_mass[b] * (rp @ rp))
        return tot

    robot = subtree(root)
    supports = [m.body(n).id for n in support_bodies]
    M_all, c_all = float(m.body_subtreemass[root]), d.subtree_com[root]
    out = {}
    for j in joints:
        jid = m.joint(j.name).id
        b = int(m.jnt_bodyid[jid])
        a, p = d.xaxis[jid], d.xanchor[jid]
        sub = subtree(b)
        m_sub, c_sub = float(m.body_subtreemass[b]), d.subtree_com[b]
        k = sum(s in sub for s in supports)
        if k:
            w = k / len(supports)
            mass = w * M_all - m_sub
            com = (w * M_all * c_all - m_sub * c_sub) / mass
            inertia = w * axis_inertia(robot, a, p) - axis_inertia(sub, a, p)
        else:
            mass, com, inertia = m_sub, c_sub, axis_inertia(sub, a, p)
        r = com - p
        lever = float(np.linalg.norm(r - a * (r @ a)))
        inertia += float(m.dof_armature[m.jnt_dofadr[jid]])
        out[j.name] = PDJointLoad(j.group, mass, lever, inertia, min(mass * _G * lever, float(j.tau_max)))
    return out


def pd_gains_from_loads(loads: dict[str, PDJointLoad], sag: float = PD_SAG,
                        damping_ratio: float = PD_DAMPING_RATIO) -> tuple[dict[str, float], dict[str, float]]:
    """PD gains per joint group from the joints' gravity loads (:func:`pd_joint_loads`).

    Per joint kp_j = min(m g l, tau_max) / ``sag``: the PD reaches the largest gravity
    torque m g l of the load it carries (whatever the load's direction), or the joint's
    torque limit if that is smaller, at the angle ``sag``. For a load at distance l from
    the axis the static sag is then at most sag / (1 - sag), and kp is 1/sag times the
    load's toppling stiffness m g l. A group takes the largest kp_j of its joints (no
    joint sags more) and kd = 2 zeta sqrt(kp I) with I the largest reflected inertia
    among its joints (each joint damped at least ``damping_ratio``).
    """
    kp: dict[str, float] = {}
    kd: dict[str, float] = {}
    for g in dict.fromkeys(v.group for v in loads.values()):
        rows = [v for v in loads.values() if v.group == g]
        kp[g] = max(v.torque for v in rows) / sag
        kd[g] = 2.0 * damping_ratio * math.sqrt(kp[g] * max(v.inertia for v in rows))
    return kp, kd


@functools.lru_cache(maxsize=None)
def _default_pd_gains(robot_name: str) -> tuple[dict[str, float], dict[str, float]]:
    robot = get_robot(robot_name)
    base = robot.spec()
    model = robot.build(RobotParams()).compile()  # the nominal robot alone
    data = mujoco.MjData(model)
    data.qpos[:] = robot.stand_qpos(model)
    mujoco.mj_forward(model, data)
    support = tuple(base.contact(n).body for n in base.default_support)
    loads = pd_joint_loads(model, data, robot.joints, base.base_body, support)
    kp, kd = pd_gains_from_loads(loads)
    return {g: kp[g] for g in robot.groups}, {g: kd[g] for g in robot.groups}


def default_pd_gains(robot: str = DEFAULT_ROBOT) -> tuple[dict[str, float], dict[str, float]]:
    """The default pd-mode gains (kp, kd) per joint group, Nm/rad and Nm s/rad:
    :func:`pd_gains_from_loads` of the nominal ``robot`` standing on both soles in its
    ``stand`` posture (TORO-like: :data:`~wbc_bench.robots.toro_like.STAND_POSTURE`), with
    ``sag`` = :data:`PD_SAG` and ``damping_ratio`` = :data:`PD_DAMPING_RATIO` (fresh dicts).
    The same for every scene and robustness kwarg (``mass_scale``): the PD is the robot's
    low-level controller, tuned on its nominal model."""
    kp, kd = _default_pd_gains(robot)
    return dict(kp), dict(kd)


def _is_real(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def _coerce(name: str, value: Any, tp: Any) -> Any:
    """``value`` of the kwarg ``name`` checked against its annotation ``tp`` (and
    normalised: numbers to ``float``/``int``, sequences to tuples); a ``TypeError``
    names the kwarg, the value and the expected type. Annotations it does not know
    (nested sequences, dicts) pass through to the config's own checks."""
    import typing

    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        if value is None and type(None) in args:
            return None
        rest = [a for a in args if a is not type(None)]
        if len(rest) == 1:
            return _coerce(name, value, rest[0])
        return value
    if origin is Literal:
        if value not in args:
            raise ValueError(f"{name}={value!r}; valid: {', '.join(repr(a) for a in args)}")
        return value
    if tp is float:
        if not _is_real(value):
            raise TypeError(f"{name}={value!r} must be a number, not {type(value).__name__}")
        return float(value)
    if tp is int:
        if _is_real(value) and float(value).is_integer():
            return int(value)
        raise TypeError(f"{name}={value!r} must be an integer")
    if tp is bool:
        if isinstance(value, (bool, np.bool_)):
            return bool(value)
        raise TypeError(f"{name}={value!r} must be True or False, not {type(value).__name__}")
    if tp is str:
        if not isinstance(value, str):
            raise TypeError(f"{name}={value!r} must be a string, not {type(value).__name__}")
        return value
    if origin is tuple:
        if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple, np.ndarray)):
            raise TypeError(f"{name}={value!r} must be a list or tuple"
                            + (f", e.g. [{value!r}]" if isinstance(value, str) else ""))
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(f"{name}[{i}]", v, args[0]) for i, v in enumerate(value))
        if len(value) != len(args):
            raise ValueError(f"{name}={value!r} must have {len(args)} entries")
        return tuple(_coerce(f"{name}[{i}]", v, a) for i, (v, a) in enumerate(zip(value, args)))
    return value


def _pd_gains(name: str, value: Any, default: dict[str, float]) -> dict[str, float]:
    """The PD gains per joint group: ``value`` (None: none) overrides ``default`` group by group."""
    if value is None:
        return dict(default)
    if not isinstance(value, dict):
        raise TypeError(f"{name}={value!r} must be a dict of gains per joint group {list(default)}")
    bad = sorted(set(value) - set(default))
    if bad:
        raise ValueError(f"{name}: unknown joint group(s) {bad}; valid: {list(default)}")
    out = dict(default)
    for g, v in value.items():
        if not _is_real(v):
            raise TypeError(f"{name}[{g!r}]={v!r} must be a number")
        check_range(f"{name}[{g!r}]", v, 0.0, 1e5)
        out[g] = float(v)
    return out


@dataclass
class EnvConfig:
    """Keyword arguments of :class:`MultiContactBalanceEnv` (all have defaults).

    Attributes:
        control: ``"torque"`` (1 kHz normalized torques) or ``"pd"`` (joint targets).
        frame_skip: physics steps per action; default 1 (torque) or 20 (pd).
        episode_seconds: simulated time before truncation (s).
        render_mode: ``None``, ``"rgb_array"`` or ``"human"``.
        width, height: render size (px).
        camera: camera name for rendering.
        flat_obs: one flat ``Box`` observation instead of the ``Dict``.
        privileged: add the ground-truth base state to the observation.
        init_noise: uniform joint-angle perturbation at reset (rad).
        ground_friction: floor friction coefficient.
        mass_scale: scales every link mass of the *simulated* robot (controllers keep
            the nominal model): robustness against model errors.
        sensor_noise: multiplies :data:`SENSOR_NOISE_STD` (0 = ideal sensors).
        joint_friction_scale: scales the joints' dry friction.
        fall_height: pelvis height below which the robot has fallen (m; < 0.9, <= 0
            turns the height criterion off).
        allowed_contacts: contact frames that may touch the ground without a fall.
        info_level: ``"full"`` (every info key, what scorers need) or ``"minimal"``
            (no contact wrenches/CoP/torques: faster steps for RL training).
        obs_dtype: ``"float64"`` or ``"float32"``, the observation arrays' dtype (and the
            observation space's). Sensors, noise and task observations are computed in
            float64 and cast last, so a float32 observation equals the float64 one cast.
            The reference controllers take either; float64 keeps their numerics exact.
        pd_action_scale: joint-target offset of a = +-1 in pd mode (rad), one for every
            joint; ``None`` (default): each joint's torque authority (:func:`pd_action_scales`).
        pd_kp, pd_kd: PD gains per joint group (Nm/rad, Nm s/rad); a group given here
            replaces that group's default, the others keep theirs. The defaults
            (:func:`default_pd_gains`) follow from the robot's masses and geometry: per
            joint kp = min(m g l, tau_max) / :data:`PD_SAG` with m the mass the joint
            carries standing on both soles in the stand posture and l the distance of
            its CoM from the joint axis (a load sags at most ~0.05 rad), the group's largest;
            kd = 2 zeta sqrt(kp I) with zeta = :data:`PD_DAMPING_RATIO` and I the
            group's largest reflected inertia (:func:`pd_gains_from_loads`): leg 3520,
            torso 42.7, arm 196, wrist 7.4 Nm/rad; kd 706, 13.0, 19.6, 0.64 Nm s/rad.
        hardware: ``"ideal"`` or ``"toro"``, the simulated robot's actuators and sensors
            (:mod:`wbc_bench.envs.hardware`): ``"toro"`` adds a 1 ms command delay, a
            40 Hz torque lag (torque mode), residual joint friction and sensor noise
            level 1 (added to ``sensor_noise``). The controllers are the same.
        robot: the simulated robot (:func:`wbc_bench.robots.list_robots`): ``"toro_like"``
            (default) or a zoo humanoid (``"talos"``, ``"g1"``, ``"alexander"``; needs the ``robots``
            extra). Observation and action sizes follow the robot's joints; categories
            whose scene is built for the TORO-like robot's body refuse other robots.
        ctrl_cost_weight, action_rate_cost_weight: weights (per second) of the reward's
            ``control`` term (mean squared normalized action) and ``action_rate`` term
            (mean squared change of it from one step to the next); rewards only, no
            effect on the simulation or the scores.
    """

    control: Literal["torque", "pd"] = "torque"
    frame_skip: int | None = None
    episode_seconds: float = 10.0
    render_mode: str | None = None
    width: int = 640
    height: int = 480
    camera: str = "track"
    flat_obs: bool = False
    privileged: bool = False
    init_noise: float = 0.01
    ground_friction: float = 1.0
    mass_scale: float = 1.0
    sensor_noise: float = 0.0
    joint_friction_scale: float = 1.0
    fall_height: float = 0.55
    allowed_contacts: tuple[str, ...] = ("left_foot", "right_foot")
    info_level: Literal["full", "minimal"] = "full"
    obs_dtype: Literal["float64", "float32"] = "float64"
    pd_action_scale: float | None = None
    pd_kp: dict[str, float] | None = None
    pd_kd: dict[str, float] | None = None
    hardware: str = "ideal"
    robot: str = DEFAULT_ROBOT
    ctrl_cost_weight: float = 1e-3
    action_rate_cost_weight: float = 0.0

    def __post_init__(self) -> None:
        import typing

        hints = typing.get_type_hints(type(self))
        for f in dataclasses.fields(self):  # types first: every later check compares numbers
            setattr(self, f.name, _coerce(f.name, getattr(self, f.name), hints.get(f.name, Any)))
        if self.episode_seconds is None:  # a category whose episode length follows its schedule
            self.episode_seconds = self._default_episode_seconds()
        get_robot(self.robot)  # ValueError naming the robots
        kp0, kd0 = default_pd_gains(self.robot)
        self.pd_kp = _pd_gains("pd_kp", self.pd_kp, kp0)
        self.pd_kd = _pd_gains("pd_kd", self.pd_kd, kd0)
        if self.control not in ("torque", "pd"):
            raise ValueError(f"control={self.control!r}; valid: 'torque', 'pd'")
        if self.frame_skip is None:
            self.frame_skip = 1 if self.control == "torque" else 20
        if not 1 <= self.frame_skip <= 1000:
            raise ValueError(f"frame_skip={self.frame_skip} outside [1, 1000] (physics steps of 1 ms per action)")
        if not (math.isfinite(self.episode_seconds) and self.frame_skip * 1e-3 <= self.episode_seconds <= 1e5):
            raise ValueError(f"episode_seconds={self.episode_seconds} outside [{self.frame_skip * 1e-3:g}, 1e5] s "
                             "(at least one step of frame_skip ms)")
        if self.render_mode not in (None, "rgb_array", "human"):
            raise ValueError(f"render_mode={self.render_mode!r}; valid: None, 'rgb_array', 'human'")
        for name in ("width", "height"):  # the rendered image's size in pixels
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"{name}={v!r} must be a positive integer (the rendered image's pixels)")
        for name in ("init_noise", "sensor_noise", "joint_friction_scale", "pd_action_scale", "ctrl_cost_weight",
                     "action_rate_cost_weight"):
            v = getattr(self, name)
            if v is None and name == "pd_action_scale":
                continue
            if not (math.isfinite(v) and v >= 0):  # (NaN < 0 is False: checked positively)
                raise ValueError(f"{name}={v} must be finite and >= 0")
        # the pelvis stands ~0.95 m high in the stand keyframe: a threshold above 0.9 m
        # would end every episode at once (<= 0: the height criterion is off, the
        # forbidden-contact one stays)
        if not (math.isfinite(self.fall_height) and self.fall_height < 0.9):
            raise ValueError(f"fall_height={self.fall_height} m must be finite and < 0.9 (the pelvis height "
                             "below which the robot has fallen; <= 0: height criterion off)")
        check_range("mass_scale", self.mass_scale, 0.5, 2.0)
        hardware_profile(self.hardware)  # ValueError naming the profiles
        if self.info_level not in ("full", "minimal"):
            raise ValueError(f"info_level={self.info_level!r}; valid: 'full', 'minimal'")
        if self.obs_dtype not in ("float64", "float32"):
            raise ValueError(f"obs_dtype={self.obs_dtype!r}; valid: 'float64', 'float32'")
        if not (math.isfinite(self.ground_friction) and 0.0 < self.ground_friction <= 5.0):
            raise ValueError(f"ground_friction={self.ground_friction} outside (0, 5]")
        if not isinstance(self.camera, str):
            raise TypeError(f"camera={self.camera!r} must be a camera name")

    def _default_episode_seconds(self) -> float:
        """Category hook: the episode length when ``episode_seconds`` is None (called
        after the kwargs' types are checked)."""
        raise ValueError("episode_seconds=None: this environment has no default episode length")

    @classmethod
    def from_kwargs(cls, kwargs: dict[str, Any]) -> "EnvConfig":
        valid = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(kwargs) - valid)
        if unknown:
            raise TypeError(f"{cls.__name__}: unknown keyword argument(s) {unknown}; valid: {sorted(valid)}")
        return cls(**kwargs)


def _no_plan() -> None:
    return None


class EnvPlanSource:
    """The :class:`~wbc_bench.plans.trajectory.PlanSource` of an env
    (:meth:`MultiContactBalanceEnv.plan_source`)."""

    __slots__ = ("_env", "trajectory")

    def __init__(self, env: "MultiContactBalanceEnv") -> None:
        self._env = env
        self.trajectory = getattr(env, "trajectory", None) or _no_plan

    @property
    def world_origin(self) -> tuple[float, float, float]:
        return self._env.stance_origin

    def __getstate__(self) -> dict[str, Any]:
        return {"_env": self._env}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state["_env"])


class MultiContactBalanceEnv(gym.Env, EzPickle):
    """Base env: a robot (default the TORO-like one) in a scene, balancing under a category's challenge.

    See the module docstring for observation, action, termination and info. Keyword
    arguments are those of :attr:`config_class` (:class:`EnvConfig` here).
    """

    #: ``render_fps`` is one frame per env step, 1 / dt: the class's is that of the default
    #: torque mode (1000); each instance sets its own (50 in pd mode), so that
    #: ``gymnasium.wrappers.RecordVideo`` of one frame per step plays in real time.
    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array", "human"], "render_fps": 1000}
    config_class: ClassVar[type[EnvConfig]] = EnvConfig
    #: One-line description (``wbc-bench list``).
    description: ClassVar[str] = "base balance environment"
    #: The robots this category's scene is built for (``robot`` kwarg); None: any robot.
    supported_robots: ClassVar[tuple[str, ...] | None] = (DEFAULT_ROBOT,)

    OBS_KEYS: ClassVar[tuple[str, ...]] = (
        "joint_pos", "joint_vel", "joint_torque", "imu_quat", "imu_gyro", "imu_acc",
        "left_foot_ft", "right_foot_ft",
    )
    PRIV_KEYS: ClassVar[tuple[str, ...]] = ("base_pos", "base_quat", "base_linvel", "base_angvel")

    def __init__(self, **kwargs: Any) -> None:
        EzPickle.__init__(self, **kwargs)
        self.cfg = self.config_class.from_kwargs(kwargs)
        cfg = self.cfg
        self.render_mode = cfg.render_mode
        self._full_info = cfg.info_level == "full"
        #: The simulated robot's actuator and sensor profile (``hardware`` kwarg).
        self.hardware = hw = hardware_profile(cfg.hardware)
        #: The simulated robot (``robot`` kwarg): joints, builder, stand configuration.
        self.robot: Robot = get_robot(cfg.robot)
        if self.supported_robots is not None and cfg.robot not in self.supported_robots:
            raise ValueError(f"{type(self).__name__}: robot={cfg.robot!r} is not supported: this scene is built for "
                             f"{', '.join(map(repr, self.supported_robots))}")
        friction = hw.frictionloss(self.robot.joints)
        hw_params = {} if hw.name == "ideal" else {
            "command_delay": hw.command_delay,
            "torque_time_constant": hw.torque_time_constant if cfg.control == "torque" else 0.0,
            **({"frictionloss": friction} if friction is not None else {})}
        self.robot_params = RobotParams(mass_scale=cfg.mass_scale, friction_scale=cfg.joint_friction_scale,
                                        **hw_params)
        self._sensor_noise = cfg.sensor_noise + hw.sensor_noise
        #: What controllers know about the robot (nominal), with this scene's posture.
        base_spec = self.robot.spec()
        self.robot_spec: RobotSpec = dataclasses.replace(
            base_spec, nominal_posture={**base_spec.nominal_posture, **self._posture_overrides()},
            **self._robot_spec_overrides(base_spec))
        spec = build_scene(self.robot_params, ground_friction=cfg.ground_friction, robot=self.robot)
        self._add_scene_objects(spec)
        self.model = finalize_scene(spec, self._stand_offset(), self.robot_spec.nominal_posture,
                                    keyframe=self._keyframe_qpos if type(self)._keyframe_qpos is not
                                    MultiContactBalanceEnv._keyframe_qpos else None, robot=self.robot)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.dt_physics = float(m.opt.timestep)
        self.frame_skip = int(cfg.frame_skip)
        self.dt = self.dt_physics * self.frame_skip
        fps = 1.0 / self.dt  # one rendered frame per env step
        self.metadata = {**type(self).metadata,
                         "render_fps": int(round(fps)) if abs(fps - round(fps)) < 1e-6 else fps}
        self.max_steps = int(round(cfg.episode_seconds / self.dt))

        # actuators: the torque joints, then the position-servoed passive joints (neck)
        joints = self.robot.joints
        self.n_act = len(joints)
        self._act_ids = np.array([m.actuator(j.name).id for j in joints])
        if not np.array_equal(self._act_ids, np.arange(len(joints))):
            raise RuntimeError("the torque actuators must come first, in the robot's joint order")
        self._act_sl = slice(0, len(joints))
        self._F, self._V = (np.zeros((int(cfg.frame_skip), len(joints))) for _ in range(2))
        self._neck_act = np.array([m.actuator(n).id for n, _ in self.robot.passive], dtype=np.int64)
        #: the passive joints' servo targets: their nominal angles
        self._passive_targets = np.array([self.robot_spec.nominal_posture.get(n, 0.0) for n, _ in self.robot.passive])
        self.tau_max = self.robot.tau_max
        self._inv_tau_max = 1.0 / self.tau_max
        jnt_ids = [m.joint(j.name).id for j in joints]
        self._act_qadr = m.jnt_qposadr[jnt_ids]
        self._act_dadr = m.jnt_dofadr[jnt_ids]
        self.q_nominal = self.robot_spec.nominal_joint_vector()
        self._configure_actuators()
        self._obs_bounds = self._configure_sensors()

        # sensors -> observation slices
        def sl(names):
            a = [m.sensor_adr[m.sensor(n).id] for n in names]
            b = [m.sensor_adr[m.sensor(n).id] + m.sensor_dim[m.sensor(n).id] for n in names]
            if any(b[i] != a[i + 1] for i in range(len(a) - 1)):
                raise RuntimeError("sensors of one observation key are not contiguous")
            return slice(a[0], b[-1])

        all_j = [j.name for j in joints] + [n for n, _ in self.robot.passive]
        self._obs_slices = {
            "joint_pos": sl([f"jpos_{n}" for n in all_j]),
            "joint_vel": sl([f"jvel_{n}" for n in all_j]),
            "joint_torque": sl([f"jtau_{j.name}" for j in joints]),
            "imu_quat": sl(["imu_quat"]),
            "imu_gyro": sl(["imu_gyro"]),
            "imu_acc": sl(["imu_acc"]),
            "left_foot_ft": sl(["left_ft_force", "left_ft_torque"]),
            "right_foot_ft": sl(["right_ft_force", "right_ft_torque"]),
            "base_pos": sl(["priv_base_pos"]),
            "base_quat": sl(["priv_base_quat"]),
            "base_linvel": sl(["priv_base_linvel"]),
            "base_angvel": sl(["priv_base_angvel"]),
        }
        self._com_sl = sl(["priv_com_pos"])
        self._comvel_sl = sl(["priv_com_vel"])
        extra = self._extra_obs_spaces()
        self._sensor_obs_keys = self.OBS_KEYS + (self.PRIV_KEYS if cfg.privileged else ())
        self.obs_keys = self._sensor_obs_keys + tuple(extra)
        #: the observation arrays' dtype (``obs_dtype``); None: float64, returned as computed
        self._obs_cast = np.dtype(np.float32) if cfg.obs_dtype == "float32" else None
        odt = np.float32 if self._obs_cast is not None else np.float64
        # bounds in the observations' dtype (rounding is monotonic: a reading within its
        # float64 bound stays within the float32 one)
        obs_spaces = {k: spaces.Box(-self._obs_bounds[k].astype(odt), self._obs_bounds[k].astype(odt),
                                    self._obs_bounds[k].shape, odt) for k in self._sensor_obs_keys}
        obs_spaces.update({k: spaces.Box(sp.low.astype(odt), sp.high.astype(odt), sp.shape, odt)
                           for k, sp in extra.items()})
        self._obs_sizes = {k: sp.shape[0] for k, sp in obs_spaces.items()}
        if cfg.flat_obs:
            low = np.concatenate([obs_spaces[k].low for k in self.obs_keys])
            high = np.concatenate([obs_spaces[k].high for k in self.obs_keys])
            self.observation_space = spaces.Box(low, high, low.shape, odt)
        else:
            self.observation_space = spaces.Dict(obs_spaces)
        # float32 as RL libraries expect; any real dtype is accepted and applied in float64
        self.action_space = spaces.Box(-1.0, 1.0, (self.n_act,), np.float32)

        # physical quantities for info / scoring
        self.contact_frame_names: tuple[str, ...] = tuple(self.robot_spec.contact_frames)
        unknown = [n for n in cfg.allowed_contacts if n not in self.robot_spec.contact_frames]
        if unknown:
            raise ValueError(f"allowed_contacts: unknown contact frame(s) {unknown}; "
                             f"valid: {sorted(self.robot_spec.contact_frames)}")
        allowed_geoms = [g for name in cfg.allowed_contacts for g in self.robot_spec.contact(name).geoms]
        self.quantities = PhysicsQuantities(
            m, self.data, [self.robot_spec.contact(n) for n in self.contact_frame_names],
            root_body=self.robot_spec.base_body, allowed_contact_geoms=allowed_geoms,
            fall_height=cfg.fall_height,
        )
        self._foot_sites = np.array([m.site(self.robot_spec.contact(n).site).id for n in self.robot_spec.default_support],
                                    dtype=np.int64)
        self._key_stand = m.key("stand").id
        self._renderer: mujoco.Renderer | None = None
        self._viewer = None
        self._steps = 0
        self._time0 = 0.0
        self._wrench: np.ndarray | None = None  # the contact wrenches of the last instant; set by reset()
        self.clip_count = 0
        #: episodes of this env that ended because the physics diverged
        self.divergence_count = 0
        self._noise_std = self._build_noise_std()
        # hot-path views on MjData (they alias its buffers for the data's lifetime)
        d = self.data
        self._sd = d.sensordata
        self._ctrl_act = d.ctrl[self._act_sl]
        self._prev_action = np.zeros(self.n_act)  # the last applied (clipped) action: the action_rate reward term
        self._force_act = d.actuator_force[self._act_sl]
        self._vel_act = d.actuator_velocity[self._act_sl]
        self._torque_mode = cfg.control == "torque"
        self._reward_keys: dict[str, str] = {}  # term -> its info key ("reward_" + term)
        # ctrl = a scale + offset: torques a tau_max, or PD targets q_nominal + a s
        if self._torque_mode:
            self._ctrl_scale, self._ctrl_offset = np.asarray(self.tau_max, float), np.zeros(self.n_act)
        else:
            kp = np.array([cfg.pd_kp[j.group] for j in joints])
            self._ctrl_scale = pd_action_scales(self.tau_max, kp, cfg.pd_action_scale)
            self._ctrl_offset = self.q_nominal
        #: True when the category perturbs the physics before every physics step; the
        #: step loop then calls the hook and keeps the mj_step2/mj_step1 split per step.
        self._has_substep_hook = type(self)._before_substep is not MultiContactBalanceEnv._before_substep
        sl_ = self._obs_slices
        #: info's sensordata entries (CoM position, velocity, base position, quaternion) and
        #: the size of its buffer (those 13, then per contact frame wrench, local wrench,
        #: position, CoP, then the joint torques; see _fill_info)
        self._info_src = np.concatenate([np.arange(x.start, x.stop) for x in
                                         (self._com_sl, self._comvel_sl, sl_["base_pos"], sl_["base_quat"])])
        assert self._info_src.shape == (13,)
        self._n_frames = len(self.contact_frame_names)
        self._info_size = 13 + (17 * self._n_frames + self.n_act if self._full_info else 0)
        self._obs_items = tuple((k, self._obs_slices[k]) for k in self._sensor_obs_keys)
        #: flat observations that are one contiguous run of sensordata: a single copy
        self._flat_slice: slice | None = None
        items = self._obs_items
        if (cfg.flat_obs and self._noise_std is None and len(self.obs_keys) == len(items)
                and all(items[i][1].stop == items[i + 1][1].start for i in range(len(items) - 1))):
            self._flat_slice = slice(items[0][1].start, items[-1][1].stop)

    # ------------------------------------------------------------------ hooks
    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        """Category hook: add scene objects to the spec before compilation."""

    def _stand_offset(self) -> tuple[float, float, float]:
        """Category hook: where the soles stand in the ``stand`` keyframe."""
        return (0.0, 0.0, 0.0)

    def _posture_overrides(self) -> dict[str, float]:
        """Category hook: joint angles of this scene's ``stand`` posture that differ from
        the robot's default (e.g. an arm reaching a support). Becomes
        ``robot_spec.nominal_posture``, used by the PD mode and the controllers."""
        return {}

    def _robot_spec_overrides(self, spec: RobotSpec) -> dict[str, Any]:
        """Category hook: fields of the robot spec that differ in this scene (e.g. the
        knees as supports: ``default_support``, ``end_effectors``, ``contact_frames``), as
        ``dataclasses.replace`` keyword arguments."""
        return {}

    def _keyframe_qpos(self, model: mujoco.MjModel) -> np.ndarray:
        """Category hook: the ``stand`` keyframe's qpos for the compiled scene ``model``
        when the soles do not stand flat on the floor (e.g. kneeling); by default
        :func:`~wbc_bench.robots.toro_like.stand_qpos` at :meth:`_stand_offset`."""
        return self.robot.stand_qpos(model, self._stand_offset(), self.robot_spec.nominal_posture)

    def _on_reset(self, options: dict[str, Any] | None) -> None:
        """Category hook: sample the episode's task with ``self.np_random``."""

    def _before_substep(self) -> None:
        """Category hook: apply perturbations before each physics step (time: data.time)."""

    def _task_info(self) -> dict[str, Any]:
        """Category hook: scene/perturbation quantities for ``info``."""
        return {}

    def _reward_terms(self, info: dict[str, Any]) -> dict[str, float]:
        """Named reward terms (training only; scoring never reads rewards).

        ``alive`` 1 per second survived; ``upright`` tolerance of the pelvis tilt
        (0.1 rad bound); ``com_centred`` tolerance of the horizontal CoM distance to the
        feet midpoint (3 cm bound, 10 cm margin); ``control`` = -``ctrl_cost_weight`` x
        the mean squared (clipped) normalized action; ``action_rate`` =
        -``action_rate_cost_weight`` x the mean squared change of it since the last step
        (chatter). Each is scaled by the step duration, so returns are per second.
        """
        upright, centred = self._shaping  # computed with the step's info numbers (_step_numbers)
        cfg, dt, n = self.cfg, self.dt, self.n_act
        return {
            "alive": dt,
            "upright": dt * upright,
            "com_centred": dt * centred,
            "control": -dt * cfg.ctrl_cost_weight * self._action_sq / n,
            "action_rate": -dt * cfg.action_rate_cost_weight * self._action_rate_sq / n,
        }

    # ------------------------------------------------------------- internals
    def _configure_actuators(self) -> None:
        m, cfg = self.model, self.cfg
        ids = self._act_ids
        if cfg.control == "torque":
            m.actuator_gainprm[ids, 0] = 1.0
            m.actuator_biastype[ids] = mujoco.mjtBias.mjBIAS_NONE
            m.actuator_biasprm[ids, :3] = 0.0
            m.actuator_ctrlrange[ids, 0] = -self.tau_max
            m.actuator_ctrlrange[ids, 1] = self.tau_max
        else:
            kp = np.array([cfg.pd_kp[j.group] for j in self.robot.joints])
            kd = np.array([cfg.pd_kd[j.group] for j in self.robot.joints])
            m.actuator_gainprm[ids, 0] = kp
            m.actuator_biastype[ids] = mujoco.mjtBias.mjBIAS_AFFINE
            m.actuator_biasprm[ids, 0] = 0.0
            m.actuator_biasprm[ids, 1] = -kp
            m.actuator_biasprm[ids, 2] = -kd
            jr = m.jnt_range[[m.joint(j.name).id for j in self.robot.joints]]
            m.actuator_ctrlrange[ids, 0] = jr[:, 0]
            m.actuator_ctrlrange[ids, 1] = jr[:, 1]
        m.actuator_forcerange[ids, 0] = -self.tau_max
        m.actuator_forcerange[ids, 1] = self.tau_max

    def _configure_sensors(self) -> dict[str, np.ndarray]:
        """Set the sensors' full-scale ranges (:data:`SENSOR_FULL_SCALE`, MuJoCo ``cutoff``)
        and return each observation key's bound b (the space is [-b, b])."""
        m, fs = self.model, SENSOR_FULL_SCALE
        weight = float(np.sum(m.body_subtreemass[m.body(self.robot_spec.base_body).id])) * 9.80665
        f_fs = fs["ft_force_body_weights"] * weight
        cutoffs = {"jpos_": fs["joint_pos"], "imu_gyro": fs["imu_gyro"], "imu_acc": fs["imu_acc"]}
        for side in ("left", "right"):
            cutoffs[f"{side}_ft_force"] = f_fs
            cutoffs[f"{side}_ft_torque"] = f_fs * fs["ft_torque_arm"]
        for i in range(m.nsensor):
            name = m.sensor(i).name
            for prefix, c in cutoffs.items():
                if name == prefix or (prefix.endswith("_") and name.startswith(prefix)):
                    m.sensor_cutoff[i] = c
        n_j = len(self.robot.joints) + len(self.robot.passive)
        ft = np.r_[np.full(3, f_fs), np.full(3, f_fs * fs["ft_torque_arm"])]
        inf = np.inf
        return {
            "joint_pos": np.full(n_j, fs["joint_pos"]), "joint_vel": np.full(n_j, inf),
            "joint_torque": np.asarray(self.tau_max, float).copy(), "imu_quat": np.ones(4),
            "imu_gyro": np.full(3, fs["imu_gyro"]), "imu_acc": np.full(3, fs["imu_acc"]),
            "left_foot_ft": ft, "right_foot_ft": ft.copy(),
            "base_pos": np.full(3, inf), "base_quat": np.ones(4), "base_linvel": np.full(3, inf),
            "base_angvel": np.full(3, inf),
        }

    def _build_noise_std(self) -> dict[str, np.ndarray] | None:
        if self._sensor_noise <= 0:
            return None
        out = {}
        for k in self.OBS_KEYS:
            n = self._obs_slices[k].stop - self._obs_slices[k].start
            s = np.full(n, SENSOR_NOISE_STD[k] * self._sensor_noise)
            if k.endswith("_ft"):
                s[3:] *= 0.1
            out[k] = s
        return out

    def _extra_obs_spaces(self) -> dict[str, spaces.Box]:
        """Category hook: observation keys that are not robot sensors (e.g. a target)."""
        return {}

    def _extra_obs(self) -> dict[str, np.ndarray]:
        """Category hook: values of :meth:`_extra_obs_spaces` keys (fresh arrays)."""
        return {}

    def _get_obs(self) -> dict[str, np.ndarray] | np.ndarray:
        obs = self._get_obs64()
        c = self._obs_cast
        if c is None:
            return obs
        if isinstance(obs, dict):
            return {k: v.astype(c) for k, v in obs.items()}
        return obs.astype(c)

    def _get_obs64(self) -> dict[str, np.ndarray] | np.ndarray:
        if self._flat_slice is not None:
            return self._sd[self._flat_slice].copy()
        sd = self._sd.copy()  # one fresh buffer a step; the keys are views into it
        obs = {k: sd[s] for k, s in self._obs_items}
        if self._noise_std is not None:
            rng = self.np_random
            for k, s in self._noise_std.items():
                if k == "imu_quat":
                    dq = rng.normal(0.0, s[0], 3)
                    qn = np.empty(4)
                    mujoco.mju_mulQuat(qn, obs[k], np.r_[1.0, 0.5 * dq])
                    obs[k] = qn / np.linalg.norm(qn)
                else:
                    o = obs[k]
                    o += rng.normal(0.0, 1.0, s.shape[0]) * s
                    b = self._obs_bounds[k]
                    np.clip(o, -b, b, out=o)  # a noisy reading saturates at the full scale as well
        if len(self.obs_keys) != len(self._sensor_obs_keys):
            obs.update(self._extra_obs())
        if self.cfg.flat_obs:
            return np.concatenate([obs[k] for k in self.obs_keys])
        return obs

    def _apply_action(self, action: Any) -> None:
        """Validate ``action``, clip it to [-1, 1] (counted) and write the actuator
        controls: torques a tau_max, or PD targets q_nominal + a s (:attr:`action_scale`)."""
        a = np.asarray(action)
        if a.dtype.kind not in "fiu":  # bool, complex, strings, objects: not a torque or a target
            raise TypeError(f"action has dtype {a.dtype}, expected real numbers (float)")
        if a.dtype != np.float64:
            a = a.astype(np.float64)
        if a.shape != (self.n_act,):
            raise ValueError(f"action has shape {a.shape}, expected ({self.n_act},)")
        sq, rate, n_out = _apply_action(a, self._ctrl_scale, self._ctrl_offset, self._ctrl_act, self._prev_action)
        if not math.isfinite(sq):
            bad = np.flatnonzero(~np.isfinite(a))
            if bad.size:
                raise ValueError(f"action contains NaN/inf at indices {bad.tolist()}")
            # finite entries whose squares overflow (|a| > 1e154): clip first, then apply
            n_huge = int(np.count_nonzero(np.abs(a) > 1.0))
            sq, rate, _ = _apply_action(np.clip(a, -1.0, 1.0), self._ctrl_scale, self._ctrl_offset, self._ctrl_act,
                                        self._prev_action)
            n_out = n_huge
        self._action_sq = sq
        self._action_rate_sq = rate
        self._n_clipped = n_out
        self.clip_count += n_out

    @property
    def action_scale(self) -> np.ndarray:
        """Per joint, what a = 1 commands (a copy): torque mode tau_max (N m), pd mode the
        joint-target offset from q_nominal (rad, :func:`pd_action_scales`)."""
        return self._ctrl_scale.copy()

    # ------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        m, d = self.model, self.data
        mujoco.mj_resetDataKeyframe(m, d, self._key_stand)
        if self.cfg.init_noise > 0:
            d.qpos[self._act_qadr] += self.np_random.uniform(-self.cfg.init_noise, self.cfg.init_noise, self.n_act)
        d.ctrl[self._neck_act] = self._passive_targets
        if self.cfg.control == "pd":
            d.ctrl[self._act_ids] = self.q_nominal
        if self.robot_params.command_delay > 0.0:  # the delayed commands before t = 0: the reset's
            for i in self._act_ids:
                mujoco.mj_initCtrlHistory(m, d, int(i), None, np.full((int(m.actuator_history[i, 0]), 1), d.ctrl[i]))
        self._steps = 0
        self.clip_count = 0
        self._n_clipped = 0
        self._action_sq = 0.0
        self._action_rate_sq = 0.0
        self._prev_action[:] = 0.0  # the action before the first: zero (the nominal posture / no torque)
        self._on_reset(options)
        mujoco.mj_forward(m, d)
        self._wrench = self.quantities.contact_wrenches().copy()
        self._time0 = float(d.time)
        return self._get_obs(), self._info(with_energy=False)

    def step(self, action):
        if self._wrench is None:
            raise gym.error.ResetNeeded(f"{type(self).__name__}.step() before reset(): call env.reset() first "
                                        "(a pickled or copied env is rebuilt from its kwargs and starts unreset)")
        self._apply_action(action)
        m, d = self.model, self.data
        force, vel = self._force_act, self._vel_act
        F, V = self._F, self._V
        n = self.frame_skip
        # Sensors are outputs only: the observation reads those of the last physics step
        # (position/velocity sensors of the final mj_step1, acceleration and force sensors
        # of the final mj_step2), so the intermediate steps skip them (mjDSBL_SENSOR;
        # bitwise the same physics, ~10 % of a physics step: benchmarks/bench_rl.py).
        q = self.quantities
        if n == 1:  # torque mode: one physics step (sensors computed; no flag bookkeeping)
            if self._has_substep_hook:
                self._before_substep()
            mujoco.mj_step2(m, d)
            # torques, joint velocities and (full info) contact wrenches of its instant t
            _after_constraints(force, vel, F, V, self._full_info, q._cfrc_ext, q.frame_body,
                               q._subtree_com[q.root], q._site_xpos, q.frame_site, self._wrench)
        else:
            self._step_physics(n, F, V)
            if self._full_info:
                q.contact_wrenches(self._wrench)  # instant t of the last step
        mujoco.mj_step1(m, d)
        self._steps += 1
        # MuJoCo resets MjData (time 0, qpos0) when the state or acceleration blows up
        # (mjWARN_BADQACC/QVEL/QPOS) and carries on: a clock that did not advance by the
        # step's physics steps is the cheap sign of it.
        diverged = abs(d.time - (self._time0 + self._steps * self.dt)) > 0.5 * self.dt_physics
        info = self._info(with_energy=True)  # (with the energy flow over the step's physics steps)
        terms = self._reward_terms(info)
        reward = 0.0
        keys = self._reward_keys
        for k, v in terms.items():
            key = keys.get(k)
            if key is None:
                key = keys[k] = "reward_" + k
            info[key] = v
            reward += v
        if diverged:
            info["fallen"] = False  # the state is MuJoCo's reset, not the robot's: no fall to judge
            info["diverged"] = True
            info["divergence"] = self._divergence_message()
            self.divergence_count += 1
        terminated = info["fallen"] or diverged
        truncated = (not terminated) and self._steps >= self.max_steps
        if terminated or truncated:
            info["termination_reason"] = "diverged" if diverged else ("fallen" if terminated else "time_limit")
        if self.render_mode == "human":
            self.render()
        return self._get_obs(), reward, terminated, truncated, info

    def _divergence_message(self) -> str:
        """Which of MuJoCo's instability checks reset the simulation, and when."""
        d = self.data
        parts = []
        for w, what in ((mujoco.mjtWarning.mjWARN_BADQACC, "acceleration"), (mujoco.mjtWarning.mjWARN_BADQVEL, "velocity"),
                        (mujoco.mjtWarning.mjWARN_BADQPOS, "position")):
            stat = d.warning[int(w)]
            if stat.number:
                dof = self.model.dof_jntid[stat.lastinfo] if what != "position" and 0 <= stat.lastinfo < self.model.nv else None
                where = f" (joint {self.model.joint(int(dof)).name!r})" if dof is not None else ""
                parts.append(f"NaN/inf/huge {what} at DoF {stat.lastinfo}{where}")
        cause = "; ".join(parts) or "the simulation clock did not advance"
        t = self._time0 + (self._steps - 1) * self.dt
        return (f"physics diverged in the step from t = {t:.3f} s: {cause}; MuJoCo reset the state "
                f"(check the env's parameters and the actions' size)")

    def _step_physics(self, n: int, F: np.ndarray, V: np.ndarray) -> None:
        """The n physics steps of one action up to the constraint forces of the last one
        (its mj_step1 follows in :meth:`step`), recording torques and joint velocities;
        sensors only in the last step."""
        m, d = self.model, self.data
        force, vel = self._force_act, self._vel_act
        opt = m.opt
        flags = opt.disableflags
        if n > 1:
            opt.disableflags = flags | _DSBL_SENSOR
        try:
            if self._has_substep_hook:
                for i in range(n):
                    self._before_substep()
                    if i == n - 1:
                        opt.disableflags = flags
                    mujoco.mj_step2(m, d)
                    F[i] = force  # torques and joint velocities of this physics step's instant
                    V[i] = vel
                    if i < n - 1:
                        mujoco.mj_step1(m, d)
            else:
                # mj_step = mj_step1 + mj_step2 (bitwise): the same physics in fewer calls
                mujoco.mj_step2(m, d)
                F[0] = force
                V[0] = vel
                for i in range(1, n - 1):
                    mujoco.mj_step(m, d)
                    F[i] = force
                    V[i] = vel
                if n > 1:
                    mujoco.mj_step1(m, d)
                    opt.disableflags = flags
                    mujoco.mj_step2(m, d)
                    F[n - 1] = force
                    V[n - 1] = vel
        finally:
            opt.disableflags = flags

    def _info(self, with_energy: bool) -> dict[str, Any]:
        d, q = self.data, self.quantities
        buf = np.empty(self._info_size)  # one fresh buffer a step; the arrays are views into it
        active = np.empty(self._n_frames, dtype=np.bool_)
        e_in, e_abs, ratio, upright, centred, bad = _step_numbers(
            self._sd, self._info_src, self._wrench, q._site_xmat, q._site_xpos, q.frame_site, self._force_act,
            5.0, self._full_info, buf, active, self._F, self._V, self._inv_tau_max, with_energy,
            self._foot_sites, d.contact.geom, q._bad_pair)
        self._shaping = (upright, centred)
        dt = self.dt_physics
        e_abs, e_in = e_abs * dt, e_in * dt
        base_pos = buf[6:9]
        fallen = bool(base_pos[2] < q.fall_height or bad)
        info = {
            "time": d.time,
            "com_pos": buf[0:3],
            "com_vel": buf[3:6],
            "base_pos": base_pos,
            "base_quat": buf[9:13],
            "fallen": fallen,
            "tau_ratio_max": ratio,
            "energy_abs": e_abs,
            "energy_in": e_in,
            "n_clipped": self._n_clipped,
            "clip_count": self.clip_count,
            "diverged": False,
        }
        if self._full_info:
            k = self._n_frames
            o = 13 + 12 * k
            local = buf[13 + 6 * k : o].reshape(k, 6)
            info["contact_wrench"] = buf[13 : 13 + 6 * k].reshape(k, 6)
            info["contact_wrench_local"] = local
            info["contact_pos"] = buf[o : o + 3 * k].reshape(k, 3)
            info["cop"] = buf[o + 3 * k : o + 5 * k].reshape(k, 2)
            info["contact_active"] = active
            info["tau"] = buf[o + 5 * k :]
        task = self._task_info()
        if task:
            info.update(task)
        return info

    # ------------------------------------------------------------ rendering
    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; set render_mode='rgb_array' or 'human'")
            return None
        if self.render_mode == "human":
            if self._viewer is None:
                if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
                    raise RuntimeError("render_mode='human' needs a display; use 'rgb_array' headless")
                from mujoco import viewer as mj_viewer

                self._viewer = mj_viewer.launch_passive(self.model, self.data)
            self._viewer.sync()
            return None
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, self.cfg.height, self.cfg.width)
        self._renderer.update_scene(self.data, camera=self.cfg.camera)
        return self._renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    # ------------------------------------------------------------ helpers
    def obs_as_dict(self, obs: dict[str, np.ndarray] | np.ndarray) -> dict[str, np.ndarray]:
        """The observation as a dict, whether or not the env returns flat observations."""
        if isinstance(obs, dict):
            return obs
        out, i = {}, 0
        for k in self.obs_keys:
            n = self._obs_sizes[k]
            out[k] = obs[i : i + n]
            i += n
        return out

    @property
    def stance_origin(self) -> tuple[float, float, float]:
        """World position of the midpoint between the soles in the ``stand`` keyframe.

        Controllers that estimate their base state anchor their world frame here.
        """
        return self._stand_offset()

    def plan_source(self) -> "EnvPlanSource":
        """The env's plan for controllers (:class:`~wbc_bench.plans.trajectory.PlanSource`):
        ``trajectory()`` — the category's ``trajectory()`` if it prescribes a motion or a
        contact sequence, else ``None`` — and ``world_origin`` (:attr:`stance_origin`)."""
        return EnvPlanSource(self)

    @property
    def sim_time(self) -> float:
        return float(self.data.time)
