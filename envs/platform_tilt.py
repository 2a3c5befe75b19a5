"""``wbc_bench/PlatformTilt-v0``: stance on a platform that tilts under both feet (active).

What it models
    Both feet stand on a 0.9 m x 0.9 m rigid plate whose top surface is at
    ``platform_height`` above the floor. The plate rotates about a horizontal hinge, the
    y axis (``axis="pitch"``) or the x axis (``"roll"``), through the point
    ``pivot_height`` above the top surface's centre (default 0: the axis lies in the sole
    plane under the stance midpoint). The angle is a right-handed rotation about +y
    (pitch: a positive angle moves the toes, at +x, down) or about +x (roll: a positive
    angle moves the left foot, at +y, up). It follows a sinusoid (continuous tilt,
    amplitude/frequency) or a sudden step or ramp (see :mod:`wbc_bench.envs.platform`
    for the profiles and why the plate is a prescribed-motion joint rather than a mocap
    body).

Reference
    EUROBENCH BEAT (sinusoidal and step tilts of a platform, PIs ``os``/``thetaf``/
    ``deltatheta``/``g``/``phi``) and COMTEST (sway response to step and sinusoidal
    surface tilts, ``pi_rcsway``/``pi_sinsway``), ``shared/PIS.md`` sections 2 and 5;
    thesis Fig. 10.1 category "surface tilts" (continuous and sudden, active).

Arguments (besides those of :class:`~wbc_bench.envs.base.EnvConfig`)
    ===================  =====  =======  ============================================
    name                 unit   default  meaning
    ===================  =====  =======  ============================================
    ``axis``             -      "pitch"  "pitch" (about y) or "roll" (about x)
    ``profile``          -      "sine"   "sine", "step" or "ramp"
    ``amplitude``        deg    4.0      tilt amplitude (sine) or final angle
                                         (step/ramp), in [0, 30]
    ``frequency``        Hz     0.5      sine frequency, in (0, 5]
    ``start_time``       s      0.5      motion onset, in [0, episode)
    ``duration``         s      0.2      step/ramp duration, in [0.01, 10]
    ``fade_in``          s      1.0      sine amplitude fade-in, in [0, 10]
    ``platform_height``  m      0.15     top surface above the floor, in [0.05, 0.5]
    ``pivot_height``     m      0.0      hinge axis above the top surface, [-1, 1]
    ===================  =====  =======  ============================================

    ``ground_friction`` (inherited) is the plate's friction.

Info keys added
    ``platform_angle`` (rad) measured hinge angle, ``platform_angle_cmd`` (rad) the
    profile value, ``platform_angvel`` (rad/s) the profile's angular velocity,
    ``platform_pos`` (3,) / ``platform_quat`` (4,) the plate body's world pose (w, x, y,
    z; the scorers measure slip and CoP in its frame).

Version history
    v0 — initial version.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import mujoco

from wbc_bench.envs.platform import PLATFORM_ARMATURE, MovingPlatformEnv, PlatformConfig

__all__ = ["PlatformTiltConfig", "PlatformTiltEnv"]

AXES = {"pitch": (0.0, 1.0, 0.0), "roll": (1.0, 0.0, 0.0)}


@dataclass
class PlatformTiltConfig(PlatformConfig):
    """Keyword arguments of :class:`PlatformTiltEnv` (see the module docstring)."""

    axis: str = "pitch"
    amplitude: float = 4.0
    pivot_height: float = 0.0

    AMPLITUDE_RANGE: ClassVar[tuple[float, float]] = (0.0, 30.0)
    AMPLITUDE_UNIT: ClassVar[str] = "deg"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.axis not in AXES:
            raise ValueError(f"axis={self.axis!r}; valid: {tuple(AXES)}")
        if not (math.isfinite(self.pivot_height) and -1.0 <= self.pivot_height <= 1.0):
            raise ValueError(f"pivot_height={self.pivot_height} m outside [-1, 1] m")


class PlatformTiltEnv(MovingPlatformEnv):
    """Stance on a platform tilting about a horizontal axis (sine, step or ramp)."""

    config_class = PlatformTiltConfig
    description = "platform tilting under both feet: sine/step/ramp (EUROBENCH BEAT / COMTEST)"
    supported_robots = None

    def _profile_scale(self) -> float:
        return math.pi / 180.0

    def _platform_body_pos(self) -> tuple[float, float, float]:
        return (0.0, 0.0, self.cfg.platform_height + self.cfg.pivot_height)

    def _add_platform_joint(self, body: mujoco.MjsBody) -> None:
        j = body.add_joint(name="platform_joint", type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(AXES[self.cfg.axis]))
        j.armature = PLATFORM_ARMATURE

    def _task_info(self) -> dict[str, Any]:
        p = self._platform_info()
        return {
            "platform_angle": p["q"],
            "platform_angle_cmd": p["cmd"],
            "platform_angvel": p["cmd_vel"],
            "platform_pos": self.data.xpos[self._pbody].copy(),
            "platform_quat": self.data.xquat[self._pbody].copy(),
        }
