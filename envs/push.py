"""``wbc_bench/Push-v0``: impulsive pushes on the pelvis or torso (active perturbation).

What it models
    One push, or a schedule of pushes, applied to a robot body as an external force
    through MuJoCo's ``xfrc_applied`` (force at a point: the torque about the body's CoM
    is added). Each push is horizontal, has an impulse J (N s), a direction (deg, world:
    0 = +x forward, 90 = +y left), a start time and a duration T (typically 0.1-0.2 s),
    and acts at a point ``push_height`` m along the body's z axis from the body origin (the
    pelvis origin is at hip height, ~0.95 m above the soles in the ``stand`` keyframe; the
    torso origin is at the waist joint 8 cm above it, the torso's CoM 22 cm above that).

    Force profile over [t0, t0 + T]: ``"rect"`` F = J / T, or ``"half_sine"``
    F(t) = (pi J / 2T) sin(pi (t - t0) / T) (an impact-like pulse). The force applied in
    each 1 ms physics step is the profile's *mean over that step*, so the delivered
    impulse sum(F_k dt) equals J exactly (to rounding), whatever t0 and T are.

Reference
    EUROBENCH DYSTURBANCE (impulsive protocol 1: a pendulum impact, ``Stability_margin``
    impulse = int F dt) and BenchBalance (pushes of given magnitude, duration,
    orientation and location; ``pi_bodysway``, ``pi_recoverytime``), see
    ``shared/PIS.md`` sections 3-4; thesis Fig. 10.1 category "pushes" (active
    environment), cf. the kick of thesis Fig. 6.5 (E3).

Arguments (besides those of :class:`~wbc_bench.envs.base.EnvConfig`)
    ===============  =====  ==========  =============================================
    name             unit   default     meaning
    ===============  =====  ==========  =============================================
    ``impulse``      N s    25.0        impulse of the single push, in [0, 300]
    ``direction``    deg    0.0         push direction (world, 0 = +x, 90 = +y);
                                        ``None``: uniform in [0, 360) per episode,
                                        sampled with the env RNG at reset
    ``push_time``    s      1.0         start of the single push, in [0, episode)
    ``duration``     s      0.1         push duration, in [0.001, 1]
    ``body``         -      "pelvis"    "pelvis" (the floating base) or "torso" (the IMU's body)
    ``push_height``  m      0.0         application point along the body z axis from
                                        the body origin, in [-0.3, 0.6]
    ``profile``      -      "rect"      "rect" or "half_sine"
    ``schedule``     -      None        list of (time s, impulse N s, direction deg
                                        or None, duration s); replaces the single push
    ===============  =====  ==========  =============================================

Info keys added
    ``push_force`` (3,) mean push force over the env step (N, world; in torque mode the
    force of its one physics step), so that sum(push_force * env.dt) is the delivered
    impulse; ``push_active`` whether a push acted during the step; ``push_index`` the
    index (in the schedule) of the last push that acted in it (-1: none);
    ``push_impulse`` (3,) impulse delivered since reset (N s, world); ``push_point``
    (3,) the current application point (world);
    ``push_directions`` (n,) the episode's push directions (deg).

Contacts: exact friction (elliptic cones, frictional impedance 100x the normal one;
:func:`~wbc_bench.envs.stance.use_exact_friction`). With MuJoCo's default soft pyramidal
friction the soles creep forward 3.5-4.8 mm under a 25 N s push (0.4-1.6 mm with exact
friction; MCB, seeds 0-3), and that creep moves the support forward: MCB's critical impulse
is ~0.25 N s (1 %) lower with exact friction (seeds 0-3: 30.75 / 29.75 / 29.5 / 28.75 N s,
bisected; pd_hold 24.1-24.4 N s either way).

Version history
    v0 — initial version.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import mujoco
import numpy as np

from wbc_bench.envs.base import EnvConfig, MultiContactBalanceEnv
from wbc_bench.envs.stance import use_exact_friction
from wbc_bench.jit import kernel

__all__ = ["BodyPush", "PushConfig", "PushEnv", "push_force_step", "check_single_push"]

BODIES = ("pelvis", "torso")
#: Overlaps of a physics step with a push shorter than this (s) are rounding noise.
_T_EPS = 1e-12
PROFILES = ("rect", "half_sine")


def _profile_integral(profile: str, impulse: float, duration: float, a: float, b: float) -> float:
    """int_a^b F(s) ds of one push of the profile, times relative to its start (N s)."""
    a, b = max(a, 0.0), min(b, duration)
    if b - a <= _T_EPS:
        return 0.0
    if profile == "rect":
        return impulse * (b - a) / duration
    w = math.pi / duration
    return 0.5 * impulse * (math.cos(w * a) - math.cos(w * b))


def push_force_step(profile: str, impulse: float, duration: float, t0: float, t: float, dt: float) -> float:
    """Force magnitude (N) over the physics step [t, t + dt): the profile's mean there."""
    return _profile_integral(profile, impulse, duration, t - t0, t + dt - t0) / dt


@kernel
def _apply_body_force(f, height, xpos, xmat, xipos, xfrc, point, impulse, step_impulse, dt):  # pragma: no cover
    """The push force f at the point ``height`` along the body's z axis from its origin:
    xfrc = (f, (point - CoM) x f) (MuJoCo's applied force at the body's CoM); the impulse
    sums grow by f dt."""
    for i in range(3):
        point[i] = xpos[i] + height * xmat[3 * i + 2]
    rx, ry, rz = point[0] - xipos[0], point[1] - xipos[1], point[2] - xipos[2]
    xfrc[0], xfrc[1], xfrc[2] = f[0], f[1], f[2]
    xfrc[3] = ry * f[2] - rz * f[1]
    xfrc[4] = rz * f[0] - rx * f[2]
    xfrc[5] = rx * f[1] - ry * f[0]
    for i in range(3):
        impulse[i] += f[i] * dt
        step_impulse[i] += f[i] * dt


@kernel
def _push_info(step_impulse, env_dt, impulse, point, dirs, buf):  # pragma: no cover - compiled
    """buf = (mean force of the env step, impulse so far, point, directions); restarts the
    step's impulse sum."""
    for i in range(3):
        buf[i] = step_impulse[i] / env_dt
        step_impulse[i] = 0.0
        buf[3 + i] = impulse[i]
        buf[6 + i] = point[i]
    for i in range(dirs.shape[0]):
        buf[9 + i] = dirs[i]


@dataclass
class PushConfig(EnvConfig):
    """Keyword arguments of :class:`PushEnv` (see the module docstring)."""

    impulse: float = 25.0
    direction: float | None = 0.0
    push_time: float = 1.0
    duration: float = 0.1
    body: str = "pelvis"
    push_height: float = 0.0
    profile: str = "rect"
    schedule: Sequence[Sequence[float | None]] | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.body not in BODIES:
            raise ValueError(f"body={self.body!r}; valid: {BODIES}")
        if self.profile not in PROFILES:
            raise ValueError(f"profile={self.profile!r}; valid: {PROFILES}")
        if not (math.isfinite(self.push_height) and -0.3 <= self.push_height <= 0.6):
            raise ValueError(f"push_height={self.push_height} m outside [-0.3, 0.6] m")
        if self.schedule is None:
            pushes = [(self.push_time, self.impulse, self.direction, self.duration)]
            names = ("push_time", "impulse", "direction", "duration")
        else:
            if isinstance(self.schedule, (str, bytes)) or not hasattr(self.schedule, "__len__"):
                raise ValueError(f"schedule={self.schedule!r} must be a list of (time, impulse, direction, duration)")
            pushes = []
            for i, p in enumerate(self.schedule):
                if len(p) != 4:
                    raise ValueError(f"schedule[{i}]={p!r} must be (time s, impulse N s, direction deg, duration s)")
                pushes.append(tuple(p))
            names = None
        checked = []
        for i, (t, j, d, T) in enumerate(pushes):
            nm = names or tuple(f"schedule[{i}].{n}" for n in ("time", "impulse", "direction", "duration"))
            t, j, T = float(t), float(j), float(T)
            if not (math.isfinite(t) and 0.0 <= t < self.episode_seconds):
                raise ValueError(f"{nm[0]}={t} s outside [0, episode_seconds={self.episode_seconds}) s")
            if not (math.isfinite(j) and 0.0 <= j <= 300.0):
                raise ValueError(f"{nm[1]}={j} N s outside [0, 300] N s")
            if d is not None and not math.isfinite(float(d)):
                raise ValueError(f"{nm[2]}={d} deg must be finite or None (random)")
            if not (math.isfinite(T) and 0.001 <= T <= 1.0):
                raise ValueError(f"{nm[3]}={T} s outside [0.001, 1] s")
            checked.append((t, j, None if d is None else float(d), T))
        self._pushes = tuple(checked)


def check_single_push(impulse: float, direction: float, time: float, duration: float,
                      episode_seconds: float) -> None:
    """Validate the ``push_*`` kwargs of an env that adds one rectangular push to its scene
    (Slope-v0, HandSupport-v0): impulse in [0, 300] N s, a finite direction (deg), start in
    [0, episode_seconds) if there is a push (impulse > 0: a zero push never starts, so a
    short episode need not contain its default start), duration in [0.001, 1] s; a
    ValueError names the kwarg."""
    if not (math.isfinite(impulse) and 0.0 <= impulse <= 300.0):
        raise ValueError(f"push_impulse={impulse} N s outside [0, 300] N s")
    if not math.isfinite(direction):
        raise ValueError(f"push_direction={direction} deg must be finite")
    if not (math.isfinite(time) and time >= 0.0):
        raise ValueError(f"push_time={time} s must be finite and >= 0")
    if impulse > 0.0 and not time < episode_seconds:
        raise ValueError(f"push_time={time} s outside [0, episode_seconds={episode_seconds}) s")
    if not (math.isfinite(duration) and 0.001 <= duration <= 1.0):
        raise ValueError(f"push_duration={duration} s outside [0.001, 1] s")


class BodyPush:
    """Horizontal pushes on one robot body through ``xfrc_applied`` (the mechanics of
    Push-v0, shared with the envs that add a push to their scene, e.g. Slope-v0).

    Args:
        model: the scene's MjModel.
        body: name of the pushed body.
        pushes: (start s, impulse N s, direction deg or None = random, duration s) each,
            validated by the env's config.
        profile: ``"rect"`` or ``"half_sine"`` (see the module docstring).
        push_height: application point along the body's z axis from its origin (m).
        dt: the physics step (s).
    """

    def __init__(self, model: mujoco.MjModel, body: str, pushes: Sequence[tuple[float, float, float | None, float]],
                 profile: str, push_height: float, dt: float) -> None:
        self._body = model.body(body).id
        self._pushes = tuple(pushes)
        self.profile, self.push_height, self.dt = profile, float(push_height), float(dt)
        n = len(self._pushes)
        self._t0 = np.array([p[0] for p in self._pushes])
        self._J = np.array([p[1] for p in self._pushes])
        self._T = np.array([p[3] for p in self._pushes])
        self._windows = [(float(p[0]), float(p[3])) for p in self._pushes]  # (start, duration)
        self._dirs = np.zeros(n)
        self._u = np.zeros((n, 3))
        self._force = np.zeros(3)  # force of the current physics step
        self._point = np.zeros(3)
        self._impulse = np.zeros(3)
        self._step_impulse = np.zeros(3)  # impulse delivered during the current env step
        self._active = -1
        self._last_active = -1
        self._data: mujoco.MjData | None = None
        self._xfrc: np.ndarray | None = None

    def reset(self, data: mujoco.MjData, rng: np.random.Generator) -> None:
        """Draw the random directions (env RNG) and clear the state and the body force."""
        for i, p in enumerate(self._pushes):
            d = p[2] if p[2] is not None else float(rng.uniform(0.0, 360.0))
            self._dirs[i] = d
            r = math.radians(d)
            self._u[i] = (math.cos(r), math.sin(r), 0.0)
        self._force[:] = 0.0
        self._impulse[:] = 0.0
        self._step_impulse[:] = 0.0
        self._active = self._last_active = -1
        data.xfrc_applied[self._body] = 0.0
        self._update_point(data)

    def _update_point(self, d: mujoco.MjData) -> None:
        b = self._body
        self._point[:] = d.xpos[b] + self.push_height * d.xmat[b].reshape(3, 3)[:, 2]

    def before_substep(self, d: mujoco.MjData) -> None:
        """Set the body force of the physics step that starts at ``d.time``."""
        dt = self.dt
        t = round(d.time / dt) * dt  # on the step grid (data.time accumulates rounding)
        f = self._force
        f[:] = 0.0
        self._active = -1
        for i, (t0, T_i) in enumerate(self._windows):  # (Python floats: this runs every physics step)
            if min(t + dt, t0 + T_i) - max(t, t0) <= _T_EPS:  # no overlap (float-safe)
                continue
            mag = push_force_step(self.profile, self._J[i], T_i, t0, t, dt)
            f += mag * self._u[i]
            self._active = self._last_active = i
        if d is not self._data:  # views on the body's rows of MjData (hot path)
            b = self._body
            self._data, self._xfrc = d, d.xfrc_applied[b]
            self._xpos, self._xmat, self._xipos = d.xpos[b], d.xmat[b], d.xipos[b]
        x = self._xfrc
        if self._active < 0:
            x[:] = 0.0
            return
        # force at the application point: add the torque about the body's CoM
        _apply_body_force(f, self.push_height, self._xpos, self._xmat, self._xipos, x, self._point,
                          self._impulse, self._step_impulse, dt)

    def info(self, env_dt: float, data: mujoco.MjData) -> dict[str, Any]:
        """The ``push_*`` info keys of the env step that just ended (``env_dt`` long), the
        application point at ``data``'s current kinematics; restarts the step's sums (call
        once per env step and at reset, after the kinematics)."""
        self._update_point(data)
        last = self._last_active
        self._last_active = -1
        buf = np.empty(9 + self._dirs.shape[0])  # one fresh buffer; the arrays are views
        _push_info(self._step_impulse, env_dt, self._impulse, self._point, self._dirs, buf)
        return {
            "push_force": buf[0:3],
            "push_active": last >= 0,
            "push_index": last,
            "push_impulse": buf[3:6],
            "push_point": buf[6:9],
            "push_directions": buf[9:],
        }


class PushEnv(MultiContactBalanceEnv):
    """Quiet stance perturbed by impulsive pushes applied as a body force."""

    config_class = PushConfig
    description = "impulsive pushes on pelvis/torso (EUROBENCH DYSTURBANCE / BenchBalance)"
    supported_robots = None

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        use_exact_friction(self.model)  # a sole under a push must stick, not creep (module doc)
        cfg = self.cfg
        m = self.model
        # "pelvis": the robot's floating base; "torso": the body that carries the chest IMU
        body = self.robot_spec.base_body if cfg.body == "pelvis" else \
            m.body(int(m.site_bodyid[m.site(self.robot_spec.imu_site).id])).name
        self.push = BodyPush(m, body, cfg._pushes, cfg.profile, cfg.push_height, self.dt_physics)

    def _on_reset(self, options: dict[str, Any] | None) -> None:
        self.push.reset(self.data, self.np_random)

    def _before_substep(self) -> None:
        self.push.before_substep(self.data)

    def _task_info(self) -> dict[str, Any]:
        # called once per env step (and at reset): report and restart the step's sums
        return self.push.info(self.dt, self.data)
